// Everything settle3d writes from a pack, for the command line and the Python module: one header
// per kind of output (the io/ layer's files include only the one they implement).
#pragma once

#include "settle3d/geometry_exports.h"
#include "settle3d/grain_table.h"
#include "settle3d/pictures.h"
#include "settle3d/report.h"
#include "settle3d/voxels.h"

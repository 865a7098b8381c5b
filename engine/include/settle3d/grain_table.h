// grains.csv: one row per grain of a pack, with its contacts, in-box measures and shape.
#pragma once

#include <filesystem>

#include "settle3d/analysis.h"
#include "settle3d/contacts.h"
#include "settle3d/grain_shape.h"
#include "settle3d/pack.h"

namespace s3d {

// Grain list: id, type, fraction, sieve size, volume, area, largest vertex-to-vertex diameter,
// CG, orientation quaternion, number of grain-grain contacts, floor and wall contact, stream
// index, and what the analysis counts: in_box (1 when any volume lies inside the box) with the
// volume and surface inside it (periodic images included). The in-box columns add up to the
// report's grain volume and inner surface. Then the shape descriptors (settle3d/grain_shape.h):
// sphericity, principal extents L, I, S, elongation I/L, flatness S/I, convexity (empty when the
// hull failed), long and short axis (unit vectors, y >= 0), long-axis plunge, short axis from
// the vertical.
void write_grain_csv(const Pack& pack, const PackContacts& contacts, const PackAnalysis& analysis,
                     const PackShapes& shapes, const std::filesystem::path& path);

}  // namespace s3d

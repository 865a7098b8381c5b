// Quality of a tetrahedral mesh: per-tetrahedron radius ratio and dihedral angles, summarised
// into the histograms of MeshQuality.
#pragma once

#include <cstddef>
#include <vector>

#include "settle3d/mesh.h"

namespace s3d {

struct TetShapes {
  std::vector<double> radius_ratio, min_dihedral_deg;  // per tetrahedron
  MeshQuality summary;
};

// points: 3 coordinates per node; tets: 4 node indices (from 0) per tetrahedron.
TetShapes measure_tet_shapes(const std::vector<double>& points, const std::vector<int>& tets);

}  // namespace s3d

// The primordial grain (paper sections 2-3): a regular icosahedron on its circumscribed sphere,
// refined n times by splitting every edge at its midpoint and pushing the new node out to the
// sphere. Level n has N = 10*4^n + 2 nodes, E = 30*4^n edges and F = 20*4^n faces (eq. 4-6).
#pragma once

#include <vector>

#include "topology.h"

namespace s3d {

inline constexpr int kMaxRefinement = 5;

struct Icosphere {
  Topology topology;
  std::vector<Vec3> vertices;  // on the unit sphere
};

// Unit circumradius; scale by r for eq. 1 (edge a = 4r / sqrt(10 + 2 sqrt 5) at level 0).
Icosphere make_icosphere(int refinement);

}  // namespace s3d

// Exact volume and surface area of the part of a closed grain mesh inside an axis-aligned box
// (paper section 12: only what lies inside the box is counted; grains that stick out are clipped).
//
// The mesh is clipped one box face at a time; each cut is closed by a fan over the cut edges, so
// the clipped surface stays a closed chain and the divergence theorem gives its volume. The fan
// may overlap itself when a cut has several loops or a concave outline: its signed areas still add
// up to the cut's exact area, which is all the integrals need.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "geometry.h"

namespace s3d {

struct InsideMeasure {
  double volume = 0.0;  // mm3 of the grain inside the box
  double area = 0.0;    // mm2 of the grain's surface inside the box (cut faces not counted)
};

InsideMeasure measure_inside_box(std::span<const Vec3> vertices,
                                 std::span<const std::array<std::uint32_t, 3>> triangles,
                                 const Aabb& box);

// The clipped surface itself: the grain's triangles inside the box plus the fan caps that close
// each cut (cap = true). A closed chain: cutting it by a plane gives closed section outlines.
struct SoupTriangle {
  Vec3 v[3];
  bool cap;  // made by a cut, not part of the grain's surface
};
void clip_to_box(std::span<const Vec3> vertices, std::span<const std::array<std::uint32_t, 3>> triangles,
                 const Aabb& box, std::vector<SoupTriangle>& out);

}  // namespace s3d

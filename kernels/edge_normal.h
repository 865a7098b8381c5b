// The normal of an edge-edge contact: across both edges, pointing out of the fixed (settled)
// solid. The post-selection of section 10 for edges asks which way the contact faces (the drop:
// does falling move the edges into each other? the pathway: does a turn push them together?), and
// the contact finder reports it as the contact's normal.
//
// Across both edges is m x n. Where the edges are parallel (|m x n| below kParallelSine of
// |m| |n|) it has no direction; the fixed solid's outward direction at its edge (e.g. the sum of
// the two adjacent faces' normals), made perpendicular to the edge, stands in for it. Either way
// it is turned to the side `outward` points to. The lengths are the caller's (it has them), so
// that every caller tests parallelism against the same numbers.
//
// The rotation kernel (rotation_contact.h) orients its normals the same way, with the moving edge
// in its pose at the contact; it keeps its own expressions (and its planar cases), which its tests
// pin down.
#pragma once

#include "kernels/tolerances.h"
#include "kernels/vec3.h"

namespace s3d::kern {

inline Vec3 edge_contact_normal(Vec3 moving_dir, Vec3 fixed_dir, Vec3 outward, double moving_len, double fixed_len) {
  Vec3 d = cross(moving_dir, fixed_dir);
  if (!(norm(d) > kParallelSine * moving_len * fixed_len))
    d = outward - (dot(outward, fixed_dir) / norm2(fixed_dir)) * fixed_dir;
  if (dot(d, outward) < 0.0) d = -1.0 * d;
  return d;
}

}  // namespace s3d::kern

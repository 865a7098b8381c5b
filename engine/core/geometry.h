// Small geometric types the engine shares: the kernels' Vec3, axis-aligned boxes, and the bridge
// to Eigen for rotations (poses are Eigen quaternions; positions stay kern::Vec3 so that the
// kernels take them without conversion).
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <limits>

#include "kernels/vec3.h"

namespace s3d {

using kern::Vec3;

inline Eigen::Vector3d to_eigen(Vec3 v) { return {v.x, v.y, v.z}; }
inline Vec3 to_vec3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// Rotation matrix applied as row-major 3x3 (cheaper to apply to thousands of vertices than a
// quaternion, and applied the same way everywhere so results are reproducible bit for bit).
struct Rotation {
  double m[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};

  static Rotation from_quaternion(const Eigen::Quaterniond& q) {
    const Eigen::Matrix3d r = q.normalized().toRotationMatrix();
    Rotation out;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) out.m[i][j] = r(i, j);
    return out;
  }
  Vec3 apply(Vec3 v) const {
    return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z,
            m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
            m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
  }
};

struct Aabb {
  Vec3 lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
          std::numeric_limits<double>::infinity()};
  Vec3 hi{-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
          -std::numeric_limits<double>::infinity()};

  void grow(Vec3 p) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  void grow(const Aabb& b) {
    grow(b.lo);
    grow(b.hi);
  }
  Aabb expanded(double r) const { return {lo - Vec3{r, r, r}, hi + Vec3{r, r, r}}; }
  Aabb translated(Vec3 d) const { return {lo + d, hi + d}; }
  // All six comparisons, without a branch between them (& rather than &&): the callers' boxes
  // meet unpredictably, and a mispredicted early exit costs more than the comparisons saved.
  bool overlaps(const Aabb& b) const {
    return (lo.x <= b.hi.x) & (b.lo.x <= hi.x) & (lo.y <= b.hi.y) & (b.lo.y <= hi.y) & (lo.z <= b.hi.z) &
           (b.lo.z <= hi.z);
  }
  bool overlaps_xz(const Aabb& b) const {
    return lo.x <= b.hi.x && b.lo.x <= hi.x && lo.z <= b.hi.z && b.lo.z <= hi.z;
  }
  bool empty() const { return lo.x > hi.x; }
};

// Hot: every preselection test reads boxes (patch, triangle, grain bounds).
static_assert(sizeof(Aabb) == 48);

}  // namespace s3d

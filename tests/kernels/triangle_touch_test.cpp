// Tests for kern::triangle_touches (kernels/triangle_touch.h), the contact finder's exact test of
// a moving and a settled triangle.
//
// Why: the bounds it applies before any closest point (the plane bound, each corner's side, the
// edges' boxes) must only skip what cannot touch. Against a brute force that takes all 6
// corner-face and 9 edge-edge closest points of every pair (tests/reference style: no bound at
// all), on random pairs placed to touch, nearly touching and apart, and on degenerate ones
// (coplanar, edge on edge, corner on corner, parallel edges, a sliver), it gives the same touches
// in the same order, and never a point that is NaN.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "kernels/proximity.h"
#include "kernels/triangle_touch.h"
#include "kernels/vec3.h"

namespace {

using s3d::kern::TouchPoint;
using s3d::kern::TriangleTouches;
using s3d::kern::Vec3;

struct Ends {
  int first, second;
};
const std::array<Ends, 3> kEnds = {{{0, 1}, {1, 2}, {2, 0}}};

s3d::kern::TouchBox grown_box(const Vec3 (&t)[3], double tol) {
  s3d::kern::TouchBox b{t[0], t[0]};
  for (const Vec3& p : t) {
    b.lo = {std::min(b.lo.x, p.x), std::min(b.lo.y, p.y), std::min(b.lo.z, p.z)};
    b.hi = {std::max(b.hi.x, p.x), std::max(b.hi.y, p.y), std::max(b.hi.z, p.z)};
  }
  b.lo = b.lo - Vec3{tol, tol, tol};
  b.hi = b.hi + Vec3{tol, tol, tol};
  return b;
}

Vec3 unit_normal(const Vec3 (&t)[3]) { return s3d::kern::normalized(s3d::kern::cross(t[1] - t[0], t[2] - t[0])); }

// Every feature pair, no bound: the touches in the kernel's order.
std::vector<TouchPoint> brute_force(const Vec3 (&m)[3], const Vec3 (&f)[3], double tol) {
  std::vector<TouchPoint> out;
  const double tol2 = tol * tol;
  const auto mbox = grown_box(m, tol), fbox = grown_box(f, tol);
  for (int k = 0; k < 3; ++k) {
    // Corners within the other's grown box only: a corner outside it is farther than tol from
    // every point of the other triangle.
    const auto qm = s3d::kern::closest_point_triangle(m[k], f[0], f[1], f[2]);
    if (qm.dist2 <= tol2 && fbox.holds(m[k]))
      out.push_back({TouchPoint::Kind::moving_corner, std::uint8_t(k), 0, 0.5 * (m[k] + qm.point)});
    const auto qf = s3d::kern::closest_point_triangle(f[k], m[0], m[1], m[2]);
    if (qf.dist2 <= tol2 && mbox.holds(f[k]))
      out.push_back({TouchPoint::Kind::fixed_corner, 0, std::uint8_t(k), 0.5 * (f[k] + qf.point)});
  }
  for (int kf = 0; kf < 3; ++kf)
    for (int km = 0; km < 3; ++km) {
      const auto cs = s3d::kern::closest_points_segments(m[kEnds[km].first], m[kEnds[km].second], f[kEnds[kf].first],
                                                         f[kEnds[kf].second]);
      if (cs.dist2 > tol2 || cs.s <= 0.0 || cs.s >= 1.0 || cs.t <= 0.0 || cs.t >= 1.0) continue;
      out.push_back({TouchPoint::Kind::edges, std::uint8_t(km), std::uint8_t(kf), 0.5 * (cs.on_first + cs.on_second)});
    }
  return out;
}

// Returns how many touches there were.
std::size_t expect_as_brute_force(const Vec3 (&m)[3], const Vec3 (&f)[3], double tol) {
  TriangleTouches got;
  const bool tested = s3d::kern::triangle_touches(m, f, unit_normal(m), unit_normal(f), grown_box(m, tol),
                                                  grown_box(f, tol), kEnds, kEnds, tol, got);
  const std::vector<TouchPoint> want = brute_force(m, f, tol);
  if (!tested) {
    EXPECT_TRUE(want.empty()) << "the plane bound skipped a pair that touches";
    return want.size();
  }
  EXPECT_EQ(static_cast<std::size_t>(got.count), want.size());
  for (std::size_t i = 0; i < want.size() && i < static_cast<std::size_t>(got.count); ++i) {
    const TouchPoint& g = got.at[i];
    EXPECT_EQ(int(g.kind), int(want[i].kind)) << i;
    EXPECT_EQ(g.moving, want[i].moving) << i;
    EXPECT_EQ(g.fixed, want[i].fixed) << i;
    EXPECT_TRUE(std::isfinite(g.point.x) && std::isfinite(g.point.y) && std::isfinite(g.point.z));
    EXPECT_EQ(g.point.x, want[i].point.x);
    EXPECT_EQ(g.point.y, want[i].point.y);
    EXPECT_EQ(g.point.z, want[i].point.z);
  }
  return want.size();
}

TEST(TriangleTouch, RandomPairsAsBruteForce) {
  std::mt19937_64 rng(27);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double tol = 1e-3;
  std::size_t touching = 0, pairs = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    Vec3 m[3], f[3];
    for (Vec3& p : f) p = {u(rng), u(rng), u(rng)};
    // The moving triangle: a copy of the fixed one's feature neighbourhood, pushed off by about the
    // tolerance, so that touches, near misses and separations all come up.
    const Vec3 anchor = f[trial % 3] + 0.5 * (u(rng) + 1.0) * (f[(trial + 1) % 3] - f[trial % 3]);
    const Vec3 n = unit_normal(f);
    const double off = tol * 3.0 * u(rng);
    for (Vec3& p : m) p = anchor + off * n + 0.5 * Vec3{u(rng), u(rng), u(rng)};
    if (trial % 4 == 0) m[0] = anchor + off * n;  // a corner at the edge point
    touching += expect_as_brute_force(m, f, tol) > 0;
    ++pairs;
  }
  // The placement must exercise both outcomes.
  EXPECT_GT(touching, pairs / 20);
  EXPECT_LT(touching, pairs);
}

TEST(TriangleTouch, DegenerateCasesAsBruteForce) {
  const double tol = 1e-3;
  const Vec3 f[3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  // Face on face (coplanar, overlapping), within and beyond the tolerance.
  for (double z : {0.0, 0.5e-3, 0.999e-3, 2.5e-3}) {
    const Vec3 m[3] = {{0.2, 0.2, z}, {0.8, 0.1, z}, {0.1, 0.8, z}};
    expect_as_brute_force(m, f, tol);
  }
  // Corner on corner, corner on edge, edge on edge (crossing, parallel and overlapping).
  {
    const Vec3 m[3] = {{0, 0, 0}, {-1, 0, 0.5}, {0, -1, 0.5}};
    expect_as_brute_force(m, f, tol);
  }
  {
    const Vec3 m[3] = {{0.5, 0, 0}, {0.5, -1, 0.5}, {0.2, -1, -0.5}};
    expect_as_brute_force(m, f, tol);
  }
  {
    const Vec3 m[3] = {{0.5, -0.5, 0.0005}, {0.5, 0.5, 0.0005}, {0.5, 0.0, 1.0}};
    EXPECT_GT(expect_as_brute_force(m, f, tol), 0u);
  }
  {
    const Vec3 m[3] = {{0.2, 0.0, 0.0002}, {0.9, 0.0, 0.0002}, {0.5, -1.0, 0.3}};  // along f's edge 0
    expect_as_brute_force(m, f, tol);
  }
  // A sliver (three corners on a line) and a repeated corner: no NaN, same answer.
  {
    const Vec3 m[3] = {{0.1, 0.1, 0.0}, {0.2, 0.2, 0.0}, {0.3, 0.3, 0.0}};
    expect_as_brute_force(m, f, tol);
  }
  {
    const Vec3 m[3] = {{0.1, 0.1, 0.0005}, {0.1, 0.1, 0.0005}, {0.3, 0.3, 0.5}};
    expect_as_brute_force(m, f, tol);
  }
}

}  // namespace

// Where two triangles touch within a tolerance: a corner of one on the other's face, or two edges
// crossing within it (the contact finder's exact test, ContactFinder::find_grain). A brute-force
// reading would take the 6 corner-face and 9 edge-edge closest points of every pair; the bounds
// below skip what cannot touch and give the same touches in the same order.
//
// Bounds. `bound` (twice the tolerance, far above rounding) is the plane bound: a triangle lying
// entirely more than `bound` off the other's plane cannot touch it (a plane's distance is a lower
// bound on the distance to anything in it). Per feature: a corner that far off the other plane
// cannot touch the other triangle, nor can an edge whose two ends lie beyond it on one side; edges
// whose boxes lie apart by more than `bound` along an axis are farther apart than that.
#pragma once

#include <algorithm>
#include <cstdint>

#include "kernels/proximity.h"
#include "kernels/vec3.h"

namespace s3d::kern {

struct TouchPoint {
  enum class Kind : std::uint8_t {
    moving_corner,  // corner `moving` of the moving triangle on the fixed face
    fixed_corner,   // corner `fixed` of the fixed triangle on the moving face
    edges,          // moving edge `moving` crosses fixed edge `fixed`
  };
  Kind kind;
  std::uint8_t moving, fixed;
  Vec3 point;  // mid-way between the two closest points
};

// At most 3 + 3 corners and 3 x 3 edge pairs.
struct TriangleTouches {
  int count = 0;
  TouchPoint at[15];
};

struct TouchBox {
  Vec3 lo, hi;
  bool holds(Vec3 p) const { return p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z && p.z <= hi.z; }
};

// m, f: the moving and the fixed triangle's corners; mn, fn: their unit normals; m_box, f_box:
// their boxes grown by the tolerance; m_ends[k], f_ends[k]: edge k's corners ({first, second});
// tol: the contact tolerance. Returns false when the plane bound keeps them apart (nothing to
// test exactly), else true with the touches in order: corners k = 0, 1, 2 (the moving one, then
// the fixed one), then edges by fixed edge, moving edge.
template <class EdgeEnds>
inline bool triangle_touches(const Vec3 (&m)[3], const Vec3 (&f)[3], Vec3 mn, Vec3 fn, const TouchBox& m_box,
                             const TouchBox& f_box, const EdgeEnds& m_ends, const EdgeEnds& f_ends, double tol,
                             TriangleTouches& out) {
  out.count = 0;
  const double bound = 2.0 * tol, tol2 = tol * tol;
  // The plane bound, both ways.
  const double d0 = dot(fn, m[0] - f[0]), d1 = dot(fn, m[1] - f[0]), d2 = dot(fn, m[2] - f[0]);
  if (std::min({d0, d1, d2}) > bound || std::max({d0, d1, d2}) < -bound) return false;
  const double e0 = dot(mn, f[0] - m[0]), e1 = dot(mn, f[1] - m[0]), e2 = dot(mn, f[2] - m[0]);
  if (std::min({e0, e1, e2}) > bound || std::max({e0, e1, e2}) < -bound) return false;
  // Each corner's side of the other plane: 1 beyond +bound, 2 beyond -bound, 0 within.
  auto side = [&](double x) { return unsigned(x > bound) | unsigned(x < -bound) << 1; };
  const unsigned mside[3] = {side(d0), side(d1), side(d2)}, fside[3] = {side(e0), side(e1), side(e2)};
  for (int k = 0; k < 3; ++k) {
    // A vertex is met again from each of its triangles; the caller's merge keeps one.
    if (mside[k] == 0 && f_box.holds(m[k])) {
      const ClosestPoint q = closest_point_triangle(m[k], f[0], f[1], f[2]);
      if (q.dist2 <= tol2)
        out.at[out.count++] = {TouchPoint::Kind::moving_corner, std::uint8_t(k), 0, 0.5 * (m[k] + q.point)};
    }
    if (fside[k] == 0 && m_box.holds(f[k])) {
      const ClosestPoint q = closest_point_triangle(f[k], m[0], m[1], m[2]);
      if (q.dist2 <= tol2)
        out.at[out.count++] = {TouchPoint::Kind::fixed_corner, 0, std::uint8_t(k), 0.5 * (f[k] + q.point)};
    }
  }
  // All six comparisons without a branch between them (| rather than ||): which pairs lie apart
  // is unpredictable.
  auto apart = [&](Vec3 a0, Vec3 a1, Vec3 b0, Vec3 b1) {
    return (std::max(a0.x, a1.x) < std::min(b0.x, b1.x) - bound) | (std::max(b0.x, b1.x) < std::min(a0.x, a1.x) - bound) |
           (std::max(a0.y, a1.y) < std::min(b0.y, b1.y) - bound) | (std::max(b0.y, b1.y) < std::min(a0.y, a1.y) - bound) |
           (std::max(a0.z, a1.z) < std::min(b0.z, b1.z) - bound) | (std::max(b0.z, b1.z) < std::min(a0.z, a1.z) - bound);
  };
  // The edges of each triangle not wholly beyond the bound on one side, in edge order, listed
  // without a branch.
  auto near_edges = [](const unsigned* sides, const EdgeEnds& ends, int* list) {
    int n = 0;
    for (int k = 0; k < 3; ++k) {
      list[n] = k;
      n += !(sides[ends[k].first] & sides[ends[k].second]);
    }
    return n;
  };
  int f_edges[3], m_edges[3];
  const int f_near = near_edges(fside, f_ends, f_edges);
  const int m_near = f_near == 0 ? 0 : near_edges(mside, m_ends, m_edges);
  for (int i = 0; i < f_near; ++i) {
    const int kf = f_edges[i];
    const Vec3 f0 = f[f_ends[kf].first], f1 = f[f_ends[kf].second];
    for (int j = 0; j < m_near; ++j) {
      const int km = m_edges[j];
      const Vec3 m0 = m[m_ends[km].first], m1 = m[m_ends[km].second];
      if (apart(m0, m1, f0, f1)) continue;  // the usual case among the pairs left
      const ClosestSegments cs = closest_points_segments(m0, m1, f0, f1);
      if (cs.dist2 > tol2) continue;
      // Ends touching are corner-face touches, found above.
      if (cs.s <= 0.0 || cs.s >= 1.0 || cs.t <= 0.0 || cs.t >= 1.0) continue;
      out.at[out.count++] = {TouchPoint::Kind::edges, std::uint8_t(km), std::uint8_t(kf),
                             0.5 * (cs.on_first + cs.on_second)};
    }
  }
  return true;
}

}  // namespace s3d::kern

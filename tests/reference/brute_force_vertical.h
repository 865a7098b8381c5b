// Brute-force references for the vertical-translation kernels (kernels/vertical_point_triangle.h
// and kernels/vertical_edge_edge.h), used only by the tests.
//
// Why a second implementation: the kernels are closed forms (Cramer's rule on the horizontal
// projection). A test that re-derived the same formulas would repeat their mistakes. These
// references reach the answer another way and share nothing with the kernels beyond the Vec3 type:
//  - the contact height is the root of a coplanarity determinant (orient3d), which is linear in
//    the vertical shift h; the root is bracketed by dense sampling and refined by bisection, all in
//    extended precision (long double);
//  - whether that contact lies on the features is decided separately, with 2D orientation signs
//    on the (x, z) projection and distances in length units;
//  - parallel / point-like projections are handled by clipping the 1D overlap along the common
//    line and sampling the gap densely over it.
// Slow and simple on purpose. Every decision also reports how far it was from flipping (margins,
// conditioning, tolerance bands), so a test can tell a real disagreement from a legitimately
// ambiguous input.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "kernels/vec3.h"

namespace s3d::ref {

using Real = long double;

// The reference's own tolerances (relative to the configuration size). They are chosen apart
// from the kernels' thresholds on purpose; inputs that fall between the two are reported through
// the ambiguity fields below, not silently decided one way.
inline constexpr Real kInsideSlack = 1e-12;    // 2D inside tests are inclusive by this much
inline constexpr Real kEdgeOnRatio = 1e-9;     // |projected area| / longest edge^2: face edge-on
inline constexpr Real kParallelSine = 1e-9;    // sine between projected directions: parallel
inline constexpr Real kLateralTol = 1e-10;     // lateral distance: on the same line / vertical
// Band around the lateral and parallel decisions inside which the kernel (whose thresholds are
// near 1e-10) and the reference may legitimately decide differently.
inline constexpr Real kBandLow = 1e-11;
inline constexpr Real kBandHigh = 1e-7;

struct RVec {
  Real x = 0, y = 0, z = 0;
};

inline RVec widen(kern::Vec3 v) { return {v.x, v.y, v.z}; }
inline RVec sub(RVec a, RVec b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline RVec lifted(RVec v, Real h) { return {v.x, v.y + h, v.z}; }
inline Real length(RVec v) { return std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z); }
inline Real length_xz(RVec v) { return std::sqrt(v.x * v.x + v.z * v.z); }
inline Real dot_xz(RVec a, RVec b) { return a.x * b.x + a.z * b.z; }

// Orientation of d relative to the plane through a, b, c: the 3x3 determinant of the rows
// b - a, c - a, d - a (six times the signed volume of the tetrahedron), expanded along row one.
inline Real orient3d(RVec a, RVec b, RVec c, RVec d) {
  const RVec u = sub(b, a), v = sub(c, a), w = sub(d, a);
  return u.x * (v.y * w.z - v.z * w.y) - u.y * (v.x * w.z - v.z * w.x) +
         u.z * (v.x * w.y - v.y * w.x);
}

// Orientation of c relative to the directed line a -> b in the horizontal (x, z) projection:
// twice the signed area of the projected triangle a, b, c.
inline Real orient2d_xz(RVec a, RVec b, RVec c) {
  return (b.x - a.x) * (c.z - a.z) - (b.z - a.z) * (c.x - a.x);
}

namespace detail {

inline bool sign_differs(Real a, Real b) { return (a < 0) != (b < 0); }

// Bisection on [a, b] where f(a) and f(b) have different signs. Stops after 200 halvings or as
// soon as the midpoint can no longer be told apart from an end (the interval stopped shrinking).
template <class F>
Real bisect(F f, Real a, Real b, Real fa) {
  for (int i = 0; i < 200; ++i) {
    const Real mid = a + (b - a) / 2;
    if (!(mid > a && mid < b)) break;
    const Real fm = f(mid);
    if (fm == 0) return mid;
    if (sign_differs(fa, fm)) {
      b = mid;
    } else {
      a = mid;
      fa = fm;
    }
  }
  return a + (b - a) / 2;
}

struct Root {
  bool found = false;
  Real h = 0;
};

// First root of f on [lo, hi]: sample densely to find a sign change, then bisect inside it.
template <class F>
Root find_root(F f, Real lo, Real hi) {
  constexpr int kSamples = 65;
  Real h_prev = lo;
  Real f_prev = f(lo);
  if (f_prev == 0) return {true, lo};
  for (int i = 1; i < kSamples; ++i) {
    const Real h = (i == kSamples - 1) ? hi : lo + (hi - lo) * i / (kSamples - 1);
    const Real fh = f(h);
    if (fh == 0) return {true, h};
    if (sign_differs(f_prev, fh)) return {true, bisect(f, h_prev, h, f_prev)};
    h_prev = h;
    f_prev = fh;
  }
  return {};
}

// Signed straddle margin of a segment whose ends lie at signed distances da, db from a line:
// positive (the nearer end's distance) when the ends are on opposite sides or on the line,
// negative when both are strictly on one side.
inline Real straddle_margin(Real da, Real db) {
  const Real nearer = std::min(std::fabs(da), std::fabs(db));
  const bool straddles = (da <= 0 && db >= 0) || (da >= 0 && db <= 0);
  return straddles ? nearer : -nearer;
}

}  // namespace detail

// ---------------------------------------------------------------------------------------------
// Point - triangle

struct PointTriangleRef {
  bool hit = false;
  Real shift = 0;           // y of the triangle above/below p minus p.y (valid when hit)
  Real margin = 0;          // signed distance of p's projection from the projected boundary (>0 in)
  Real size = 0;            // longest projected edge: the length unit of margin
  Real conditioning = 0;    // |projected area| / longest 3D edge^2 (0 = seen edge-on)
  bool root_missing = false;  // inside, yet no sign change in the bracket: reference inconsistent
};

inline PointTriangleRef brute_force_point_triangle(kern::Vec3 p_in, kern::Vec3 n0_in,
                                                   kern::Vec3 n1_in, kern::Vec3 n2_in) {
  const RVec p = widen(p_in);
  const RVec corner[3] = {widen(n0_in), widen(n1_in), widen(n2_in)};
  PointTriangleRef r;

  Real longest = 0;
  for (int i = 0; i < 3; ++i) {
    const RVec edge = sub(corner[(i + 1) % 3], corner[i]);
    longest = std::max(longest, length(edge));
    r.size = std::max(r.size, length_xz(edge));
  }
  const Real area2 = orient2d_xz(corner[0], corner[1], corner[2]);
  r.conditioning = longest > 0 ? std::fabs(area2) / (longest * longest) : 0;
  if (!(r.conditioning > kEdgeOnRatio)) return r;  // edge-on from above: nothing to land on

  // Signed distance of p + h*y from the plane, as a function of h. Linear in h; its slope says
  // how far from vertical the face is, independently of the projected area above.
  auto plane_side = [&](Real h) { return orient3d(corner[0], corner[1], corner[2], lifted(p, h)); };
  const Real ylo = std::min({corner[0].y, corner[1].y, corner[2].y});
  const Real yhi = std::max({corner[0].y, corner[1].y, corner[2].y});
  // Any contact on the (slightly inflated) triangle has its height within the y-range; pad it.
  const Real lo = ylo - p.y - longest, hi = yhi - p.y + longest;
  const Real slope = (plane_side(hi) - plane_side(lo)) / (hi - lo);
  if (!(std::fabs(slope) > kEdgeOnRatio * longest * longest)) return r;

  // Inside test on the projection: distance from each edge line, positive towards the opposite
  // corner (orient2d of an edge and its opposite corner always has the sign of area2).
  const Real orientation = area2 > 0 ? 1 : -1;
  r.margin = std::numeric_limits<Real>::infinity();
  for (int i = 0; i < 3; ++i) {
    const RVec e0 = corner[i], e1 = corner[(i + 1) % 3];
    const Real dist = orientation * orient2d_xz(e0, e1, p) / length_xz(sub(e1, e0));
    r.margin = std::min(r.margin, dist);
  }
  if (r.margin < -kInsideSlack * r.size) return r;

  const detail::Root root = detail::find_root(plane_side, lo, hi);
  if (!root.found) {
    r.root_missing = true;
    return r;
  }
  r.hit = true;
  r.shift = root.h;
  return r;
}

// ---------------------------------------------------------------------------------------------
// Edge - edge (segment m0-m1 moves vertically, n0-n1 is fixed)

struct EdgeEdgeRef {
  bool hit = false;
  Real shift = 0;           // y on n minus y on m where the projections meet (largest if many)
  Real margin = 0;          // signed distance from the along-line boundary of the decision (>0 in);
                            // +inf where the decision has no such boundary
  Real size = 0;            // longest 3D segment: the length unit of margin
  Real conditioning = 0;    // |cross of projected directions| / size^2 (regular branch only)
  bool parallel = false;    // decided by the overlap branch (parallel or point-like projections)
  bool near_tolerance = false;  // a lateral / vertical / parallel decision fell in the band
  bool root_missing = false;    // crossing found, yet no sign change: reference inconsistent
};

namespace detail {

// Parallel or point-like projections: the contact, if any, lies where the projections overlap.
inline EdgeEdgeRef edge_edge_overlap(RVec m0, RVec m1, RVec n0, RVec n1, EdgeEdgeRef r) {
  r.parallel = true;
  const RVec dm = sub(m1, m0), dn = sub(n1, n0);
  const Real lm = length_xz(dm), ln = length_xz(dn);
  const Real lateral_tol = kLateralTol * r.size;
  auto in_band = [&](Real v) { return v > kBandLow * r.size && v < kBandHigh * r.size; };
  const bool m_point = lm <= lateral_tol, n_point = ln <= lateral_tol;
  const Real m_low = std::min(m0.y, m1.y);   // a vertical moving segment lands on its lowest end
  const Real n_high = std::max(n0.y, n1.y);  // a vertical fixed segment is met at its highest end
  r.margin = std::numeric_limits<Real>::infinity();

  if (m_point && n_point) {
    const Real gap = length_xz(sub(n0, m0));
    if (in_band(gap)) r.near_tolerance = true;
    if (gap > lateral_tol) return r;
    r.hit = true;
    r.shift = n_high - m_low;
    return r;
  }
  if (m_point) {
    // Where along n's projection the vertical moving segment stands, and how far off it.
    const Real t = dot_xz(sub(m0, n0), dn) / (ln * ln);
    const Real off = std::fabs(orient2d_xz(n0, n1, m0)) / ln;
    if (in_band(off)) r.near_tolerance = true;
    r.margin = std::min(t, 1 - t) * ln;
    if (off > lateral_tol || r.margin < -kInsideSlack * r.size) return r;
    r.hit = true;
    r.shift = (n0.y + std::clamp<Real>(t, 0, 1) * dn.y) - m_low;
    return r;
  }
  if (n_point) {
    const Real s = dot_xz(sub(n0, m0), dm) / (lm * lm);
    const Real off = std::fabs(orient2d_xz(m0, m1, n0)) / lm;
    if (in_band(off)) r.near_tolerance = true;
    r.margin = std::min(s, 1 - s) * lm;
    if (off > lateral_tol || r.margin < -kInsideSlack * r.size) return r;
    r.hit = true;
    r.shift = n_high - (m0.y + std::clamp<Real>(s, 0, 1) * dm.y);
    return r;
  }
  // Both extended and parallel: they share a line only if n's ends lie on m's line.
  const Real off =
      std::max(std::fabs(orient2d_xz(m0, m1, n0)), std::fabs(orient2d_xz(m0, m1, n1))) / lm;
  if (in_band(off)) r.near_tolerance = true;
  if (off > lateral_tol) return r;
  // 1D interval clipping in m's own parameter s: n's ends sit at sn0, sn1 on the common line.
  const Real sn0 = dot_xz(sub(n0, m0), dm) / (lm * lm);
  const Real sn1 = dot_xz(sub(n1, m0), dm) / (lm * lm);
  Real lo = std::max<Real>(0, std::min(sn0, sn1));
  Real hi = std::min<Real>(1, std::max(sn0, sn1));
  r.margin = (hi - lo) * lm;  // overlap length; negative = gap between the nearest ends
  if (r.margin < -kInsideSlack * r.size) return r;
  if (hi < lo) lo = hi = (lo + hi) / 2;  // touching within the slack: a single point
  // Dense sampling of the vertical gap over the overlap, ends included. The gap is linear, so
  // the largest sample is at an end; sampling the inside as well guards that reasoning.
  constexpr int kSamples = 65;
  Real best = -std::numeric_limits<Real>::infinity();
  for (int k = 0; k < kSamples; ++k) {
    const Real s = (k == kSamples - 1) ? hi : lo + (hi - lo) * k / (kSamples - 1);
    const RVec on_m = {m0.x + s * dm.x, m0.y + s * dm.y, m0.z + s * dm.z};
    // The fixed segment's y at the same (x, z): its 1D parameter along the common line.
    const Real t = std::clamp<Real>(dot_xz(sub(on_m, n0), dn) / (ln * ln), 0, 1);
    const Real y_fixed = n0.y + t * dn.y;
    best = std::max(best, y_fixed - on_m.y);
  }
  r.hit = true;
  r.shift = best;
  return r;
}

}  // namespace detail

inline EdgeEdgeRef brute_force_edge_edge(kern::Vec3 m0_in, kern::Vec3 m1_in, kern::Vec3 n0_in,
                                         kern::Vec3 n1_in) {
  const RVec m0 = widen(m0_in), m1 = widen(m1_in), n0 = widen(n0_in), n1 = widen(n1_in);
  const RVec dm = sub(m1, m0), dn = sub(n1, n0);
  EdgeEdgeRef r;
  r.size = std::max(length(dm), length(dn));
  const Real lm = length_xz(dm), ln = length_xz(dn);
  const Real lateral_tol = kLateralTol * r.size;
  auto in_band = [&](Real v) { return v > kBandLow * r.size && v < kBandHigh * r.size; };
  if (in_band(lm) || in_band(ln)) r.near_tolerance = true;
  if (lm <= lateral_tol || ln <= lateral_tol) return detail::edge_edge_overlap(m0, m1, n0, n1, r);

  // The moving segment lifted by h and the fixed one are coplanar exactly when their lines meet;
  // the determinant is linear in h and its slope measures how far from parallel they are.
  auto coplanar = [&](Real h) { return orient3d(lifted(m0, h), lifted(m1, h), n0, n1); };
  const Real slope = (coplanar(r.size) - coplanar(-r.size)) / (2 * r.size);
  const Real sine = std::fabs(slope) / (lm * ln);
  if (sine > kBandLow && sine < kBandHigh) r.near_tolerance = true;
  if (!(sine > kParallelSine)) return detail::edge_edge_overlap(m0, m1, n0, n1, r);
  r.conditioning = std::fabs(slope) / (r.size * r.size);

  // The projections cross iff each segment straddles the other's line.
  const Real n_vs_m =
      detail::straddle_margin(orient2d_xz(m0, m1, n0) / lm, orient2d_xz(m0, m1, n1) / lm);
  const Real m_vs_n =
      detail::straddle_margin(orient2d_xz(n0, n1, m0) / ln, orient2d_xz(n0, n1, m1) / ln);
  r.margin = std::min(n_vs_m, m_vs_n);
  if (r.margin < -kInsideSlack * r.size) return r;

  // At the crossing, y_n - y_m lies between these extremes; pad so the root is strictly inside.
  const Real lo = std::min(n0.y, n1.y) - std::max(m0.y, m1.y) - r.size;
  const Real hi = std::max(n0.y, n1.y) - std::min(m0.y, m1.y) + r.size;
  const detail::Root root = detail::find_root(coplanar, lo, hi);
  if (!root.found) {
    r.root_missing = true;
    return r;
  }
  r.hit = true;
  r.shift = root.h;
  return r;
}

}  // namespace s3d::ref

// Brute-force references for the rotation contact kernels (kernels/rotation_contact.h), used only
// by the tests.
//
// Why a second implementation: the kernels intersect the moving feature's circle (or the moving
// line's swept hyperboloid) with the fixed feature in closed form (acos of a circle-plane ratio,
// roots of the radius quadratic). A test that re-derived those formulas would repeat their
// mistakes. These references never solve for the angle; they turn the moving feature in small
// steps and watch a signed quantity change sign:
//  - point - plane / triangle: the signed distance of the turned point from the plane (positive
//    on the outward side);
//  - edge - edge: the orientation determinant of the turned moving segment against the fixed one
//    (orient3d(m0', m1', n0, n1)), which vanishes exactly when the two lines meet (or are
//    parallel), and whose sign, multiplied by the side of bn the line normal falls on, says which
//    side of the fixed edge the moving line is on.
// The turn [0, max_angle] is sampled at kStepsPerTurn steps per full turn, with the first step
// split into kFineSplit finer ones (contacts just after theta = 0 and small max_angle). Every
// local extremum of the sampled sequence that could come close to zero is refined by
// golden-section search and inserted as an extra sample, so the samples split the turn into
// monotonic pieces and two crossings can never hide inside one step. Each sign change is bisected
// until the bracket stops shrinking (about 1e-19 rad). Samples and halvings are evaluated in
// double first for speed; any value whose sign rounding could decide (within 1e-12 of the terms'
// size from zero) is evaluated again in long double, so every sign used is the long-double sign.
// Whether a crossing is a contact (inside the triangle, within both segments, moving into the
// fixed feature) is decided afterwards, at the crossing, in long double, with the reference's own
// inside tests and closest-point parameters.
// Slow and simple on purpose. Every decision also reports whether it was close to flipping
// (crossing on a feature boundary, near-tangent crossing, crossing at 0 or max_angle, normal
// nearly perpendicular to bn), so a test can tell a real disagreement from an input the kernel
// may legitimately decide either way.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <vector>

#include "kernels/vec3.h"

namespace s3d::ref::rot {

using Real = long double;

inline constexpr Real kPi = 3.141592653589793238462643383279502884L;
inline constexpr Real kTwoPi = 2 * kPi;
inline constexpr Real kInf = std::numeric_limits<Real>::infinity();

// Sampling of the turn.
inline constexpr int kStepsPerTurn = 4096;
inline constexpr int kFineSplit = 64;

// The reference's own decision bands (chosen apart from the kernels' 1e-12 slacks on purpose).
// A crossing whose decision falls inside a band is reported as ambiguous, not decided.
struct Bands {
  Real param = 1e-9L;       // barycentric / segment parameter distance from the boundary
  Real angle = 1e-10L;      // rad: crossing this close to 0 or to max_angle
  Real tangent = 1e-6L;     // sine between the velocity and the surface: near-tangent crossing
  Real orientation = 1e-9L; // sine between the line normal and bn's plane: sign of the normal
  Real parallel = 1e-9L;    // sine between the two lines at a crossing: parallel lines
  Real gap = 1e-9L;         // lines / points this close (relative to the scale) count as meeting
};

// A 3-vector in either precision: the references work in long double (Real) and sample in
// double first; the same formulas are written once for both.
template <class T>
struct V3 {
  T x = 0, y = 0, z = 0;
};
using RVec = V3<Real>;
using DVec = V3<double>;

inline RVec widen(kern::Vec3 v) { return {v.x, v.y, v.z}; }
inline DVec narrow(RVec v) {
  return {static_cast<double>(v.x), static_cast<double>(v.y), static_cast<double>(v.z)};
}
template <class T> V3<T> operator+(V3<T> a, V3<T> b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
template <class T> V3<T> operator-(V3<T> a, V3<T> b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
template <class T> V3<T> operator*(T s, V3<T> a) { return {s * a.x, s * a.y, s * a.z}; }
template <class T> T dot(V3<T> a, V3<T> b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
template <class T> V3<T> cross(V3<T> a, V3<T> b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <class T> T length(V3<T> a) { return std::sqrt(dot(a, a)); }

// p turned about +z by the angle whose cosine and sine are c and s.
template <class T> V3<T> turned(V3<T> p, T c, T s) {
  return {c * p.x - s * p.y, s * p.x + c * p.y, p.z};
}

// A vector or a number held in both precisions; pick<T>() returns the one matching T.
struct BVec {
  RVec wide;
  DVec fast;
  explicit BVec(RVec v) : wide(v), fast(narrow(v)) {}
  template <class T> const V3<T>& pick() const {
    if constexpr (std::is_same_v<T, double>) return fast; else return wide;
  }
};
struct BReal {
  Real wide;
  double fast;
  explicit BReal(Real v) : wide(v), fast(static_cast<double>(v)) {}
  template <class T> T pick() const {
    if constexpr (std::is_same_v<T, double>) return fast; else return wide;
  }
};

// ---------------------------------------------------------------------------------------------
// Marching

namespace detail {

// The sample angles: -h, then [0, h] in kFineSplit steps, then 2h, 3h, ... up to a bit more than
// a full turn (h = 2 pi / kStepsPerTurn). Cosines and sines in long double and rounded to double
// (for the fast first pass), as separate arrays so that the sampling loop vectorises.
struct SampleTable {
  std::vector<Real> theta, c, s;
  std::vector<double> cd, sd;
};

inline const SampleTable& sample_table() {
  static const SampleTable table = [] {
    SampleTable t;
    const Real h = kTwoPi / kStepsPerTurn;
    auto add = [&](Real a) {
      const Real c = std::cos(a), s = std::sin(a);
      t.theta.push_back(a);
      t.c.push_back(c);
      t.s.push_back(s);
      t.cd.push_back(static_cast<double>(c));
      t.sd.push_back(static_cast<double>(s));
    };
    add(-h);
    for (int k = 0; k <= kFineSplit; ++k) add(h * k / kFineSplit);
    for (int k = 2; k <= kStepsPerTurn + 2; ++k) add(h * k);
    return t;
  }();
  return table;
}

struct Point {
  Real theta;
  double f;  // sign-exact (re-evaluated in long double when rounding could decide it)
};

}  // namespace detail

// What a crossing turned out to be.
enum class Verdict { kSkip, kHit, kAmbiguous };

struct Event {
  bool hit = false;
  bool ambiguous = false;    // the first decisive crossing was in a band: excluded
  bool degenerate = false;   // the tracked quantity vanishes all along the turn
  const char* reason = "";   // why ambiguous
  Real angle = kInf;         // of the hit (or of the ambiguous crossing)
  int crossings = 0;         // crossings classified in [0, max_angle]
  int refined_extrema = 0;   // sampled extrema refined because they might reach zero
};

// First crossing of f (a function of the turn angle theta >= 0) in [0, max_angle] that
// `classify` accepts. f_cs(c, s) evaluates f at the angle with cosine c and sine s; it is called
// with doubles for the samples and the first halvings (the fast pass) and with long doubles
// wherever a double's rounding could decide a sign. `magnitude` is the size of f's terms: a
// double value within 1e-12 of it from zero is evaluated again in long double, and f counts as
// identically zero when it stays within 1e-13 of it all around the turn.
// classify(theta, direction, uncertainty) is called for every crossing in order, direction -1
// when f goes from > 0 to <= 0, +1 the other way; it may widen `uncertainty` (rad, how far from 0
// or max_angle the crossing must be to be decided; bands.angle by default) when the crossing is
// ill-conditioned. `curvature` bounds |f''|: a sampled extremum whose value exceeds
// curvature * (bracket width)^2 cannot reach zero in its bracket and is not refined.
template <class F, class C>
Event first_event(F f_cs, Real max_angle, Real magnitude, Real curvature, C classify,
                  const Bands& bands = {}) {
  const detail::SampleTable& tab = detail::sample_table();
  const Real h = kTwoPi / kStepsPerTurn;
  const double guard = static_cast<double>(1e-12L * magnitude);
  // f at an arbitrary angle: double first, long double when the double is too close to zero.
  auto f = [&](Real theta) -> double {
    const double td = static_cast<double>(theta);
    const double fast = f_cs(std::cos(td), std::sin(td));
    if (std::fabs(fast) > guard) return fast;
    return static_cast<double>(f_cs(std::cos(theta), std::sin(theta)));
  };
  auto f_wide = [&](Real theta) { return f_cs(std::cos(theta), std::sin(theta)); };

  Event ev;
  // Identically zero (a circle in the plane, two edges in one plane z = const): no crossings.
  Real fmax = 0;
  for (std::size_t i = kFineSplit + 2; i < tab.theta.size(); i += 64)
    fmax = std::max(fmax, std::fabs(f_cs(tab.c[i], tab.s[i])));
  if (!(fmax > 1e-13L * magnitude)) {
    ev.degenerate = true;
    return ev;
  }

  // Samples up to the first one beyond max_angle + h.
  const std::size_t n = std::min<std::size_t>(
      tab.theta.size(),
      std::upper_bound(tab.theta.begin(), tab.theta.end(), max_angle + h) - tab.theta.begin() + 1);
  thread_local std::vector<double> fv;
  fv.resize(n);
  {
    const double* cd = tab.cd.data();
    const double* sd = tab.sd.data();
    double* out = fv.data();
    for (std::size_t i = 0; i < n; ++i) out[i] = f_cs(cd[i], sd[i]);
  }
  for (std::size_t i = 0; i < n; ++i)
    if (std::fabs(fv[i]) <= guard) fv[i] = static_cast<double>(f_cs(tab.c[i], tab.s[i]));

  // Refine the sampled local extrema that could reach zero (golden section on the bracket of
  // the neighbours, long double) and insert them as extra samples.
  thread_local std::vector<detail::Point> extra;
  extra.clear();
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const double d1 = fv[i] - fv[i - 1], d2 = fv[i + 1] - fv[i];
    const bool is_max = d1 >= 0 && d2 <= 0, is_min = d1 <= 0 && d2 >= 0;
    if (!(is_max || is_min) || (d1 == 0 && d2 == 0)) continue;
    const Real w = tab.theta[i + 1] - tab.theta[i - 1];
    if (std::fabs(fv[i]) > curvature * w * w) continue;  // cannot reach zero in there
    ++ev.refined_extrema;
    const Real sign = is_max ? -1 : 1;  // minimise sign * f
    Real a = tab.theta[i - 1], b = tab.theta[i + 1];
    const Real g = 0.6180339887498948482L;
    Real x1 = b - g * (b - a), x2 = a + g * (b - a);
    Real f1 = sign * f_wide(x1), f2 = sign * f_wide(x2);
    for (int it = 0; it < 200 && b - a > 1e-15L * (1 + std::fabs(b)); ++it) {
      if (f1 < f2) {
        b = x2;
        x2 = x1;
        f2 = f1;
        x1 = b - g * (b - a);
        f1 = sign * f_wide(x1);
      } else {
        a = x1;
        x1 = x2;
        f1 = f2;
        x2 = a + g * (b - a);
        f2 = sign * f_wide(x2);
      }
    }
    const Real te = (a + b) / 2;
    extra.push_back({te, static_cast<double>(f_wide(te))});
  }
  // The samples, merged with the extrema when there are any.
  thread_local std::vector<detail::Point> merged;
  const detail::Point* pts;
  std::size_t count;
  if (extra.empty()) {
    merged.resize(n);
    for (std::size_t i = 0; i < n; ++i) merged[i] = {tab.theta[i], fv[i]};
  } else {
    merged.clear();
    for (std::size_t i = 0; i < n; ++i) merged.push_back({tab.theta[i], fv[i]});
    merged.insert(merged.end(), extra.begin(), extra.end());
    std::sort(merged.begin(), merged.end(),
              [](const detail::Point& p, const detail::Point& q) { return p.theta < q.theta; });
  }
  pts = merged.data();
  count = merged.size();

  // Crossings a little beyond max_angle are still classified: one that is a hit within its
  // own uncertainty of max_angle is ambiguous, not a miss.
  const Real window = 1e-6L;
  for (std::size_t i = 0; i + 1 < count; ++i) {
    const bool lo_pos = pts[i].f > 0, hi_pos = pts[i + 1].f > 0;
    if (lo_pos == hi_pos) continue;
    Real lo = pts[i].theta, hi = pts[i + 1].theta;
    if (lo > max_angle + window) break;
    // Bisection until the bracket stops shrinking (about 1e-19 rad).
    for (int it = 0; it < 200; ++it) {
      const Real mid = lo + (hi - lo) / 2;
      if (!(mid > lo && mid < hi)) break;
      if ((f(mid) > 0) == lo_pos) {
        lo = mid;
      } else {
        hi = mid;
      }
    }
    const Real root = lo + (hi - lo) / 2;
    if (root < -window) continue;  // crossed well before the turn starts
    if (root > max_angle + window) break;
    Real uncertainty = bands.angle;
    const Verdict v = classify(root, lo_pos ? -1 : +1, uncertainty);
    if (v == Verdict::kSkip) continue;
    const bool at_start = std::fabs(root) <= uncertainty;
    const bool at_end = std::fabs(root - max_angle) <= uncertainty;
    if (!at_start && root < 0) continue;     // crossed before the turn starts
    if (!at_end && root > max_angle) break;  // after the turn ends: no hit
    ++ev.crossings;
    ev.angle = root;
    if (v == Verdict::kAmbiguous) {
      ev.ambiguous = true;
      if (!*ev.reason) ev.reason = "classify";
      return ev;
    }
    if (at_start || at_end) {
      ev.ambiguous = true;
      ev.reason = at_start ? "crossing at theta = 0" : "crossing at max_angle";
      return ev;
    }
    ev.hit = true;
    return ev;
  }
  return ev;
}

// ---------------------------------------------------------------------------------------------
// Point - plane / point - triangle

struct PointContactRef {
  Event event;
  RVec point;                // the turned point at the hit
  Real s = 0, t = 0;         // barycentric weights of n1 and n2 (triangle)
  Real margin = 0;           // smallest barycentric weight at the hit (triangle)
  Real transversality = 0;   // |sine| between the velocity and the surface at the hit
  // Rad of angle per unit relative perturbation of the coordinates at the first decisive
  // crossing: rounding the inputs alone moves the true angle by about 1e-16 times this.
  Real conditioning = 0;
  const char* reason = "";   // why ambiguous
};

// Rate of a distance-like function over the given speed, by central differences: the sine
// between the velocity and the surface when f is a distance and `speed` the point's speed.
template <class F>
Real crossing_sine(F dist, Real theta, Real speed) {
  const Real d = 1e-7L;
  return std::fabs(dist(theta + d) - dist(theta - d)) / (2 * d) / speed;
}

// Moving point p (turned by sense * theta) against the plane through `origin` with outward normal
// `normal`; if `triangle` is given, the crossing must also lie in the triangle.
inline PointContactRef point_surface_impl(kern::Vec3 p_in, RVec normal, RVec origin,
                                          const RVec* triangle, double sense, double max_angle,
                                          const Bands& bands) {
  PointContactRef r;
  const RVec p = widen(p_in);
  const RVec u = (1 / length(normal)) * normal;
  const BVec pb(p), ub(u);
  const BReal offset(dot(u, origin));
  const Real sg = sense;
  const Real rho = std::hypot(p.x, p.y);
  Real scale = length(p);
  if (triangle) {
    for (int i = 0; i < 3; ++i) scale = std::max(scale, length(triangle[i]));
  } else {
    scale = std::max(scale, std::fabs(offset.wide));
  }
  // Signed distance of the turned point from the plane (positive on the outward side).
  auto dist_cs = [&](auto c, auto s) {
    using T = decltype(c);
    return dot(ub.pick<T>(), turned(pb.pick<T>(), c, T(sg) * s)) - offset.pick<T>();
  };
  auto dist = [&](Real theta) { return dist_cs(std::cos(theta), std::sin(theta)); };

  auto classify = [&](Real theta, int direction, Real& uncertainty) {
    const RVec x = turned(p, std::cos(theta), sg * std::sin(theta));
    Real lam[3] = {1, 0, 0};
    Real margin = kInf;
    if (triangle) {
      // Weight of each corner: signed distance of x from the opposite edge over the corner's
      // distance from it, both measured in the plane (cross products along the normal).
      for (int i = 0; i < 3; ++i) {
        const RVec a = triangle[(i + 1) % 3], b = triangle[(i + 2) % 3], c = triangle[i];
        const RVec e = b - a;
        lam[i] = dot(cross(e, x - a), u) / dot(cross(e, c - a), u);
      }
      margin = std::min({lam[0], lam[1], lam[2]});
      if (margin < -bands.param) return Verdict::kSkip;
    }
    const Real sine = crossing_sine(dist, theta, rho);
    r.point = x;
    r.s = lam[1];
    r.t = lam[2];
    r.margin = margin;
    r.transversality = sine;
    r.conditioning = scale / (rho * sine);
    uncertainty = bands.angle + 1e-14L * r.conditioning;
    if (sine < bands.tangent) {  // the direction itself is in doubt
      r.reason = "near-tangent crossing";
      return Verdict::kAmbiguous;
    }
    if (direction > 0) return Verdict::kSkip;  // leaving: never a hit, wherever it is
    if (triangle && margin <= bands.param) {
      r.reason = "crossing on the triangle boundary";
      return Verdict::kAmbiguous;
    }
    return Verdict::kHit;
  };
  if (!(rho > 0)) return r;  // on the axis: the point does not move
  // |f''| <= rho for a unit normal.
  r.event = first_event(dist_cs, max_angle, scale, rho, classify, bands);
  if (r.event.ambiguous && *r.reason) r.event.reason = r.reason;
  return r;
}

inline PointContactRef brute_force_point_plane(kern::Vec3 p, kern::Vec3 n, double c,
                                               double sense, double max_angle,
                                               const Bands& bands = {}) {
  const RVec nn = widen(n);
  const RVec origin = (Real(c) / dot(nn, nn)) * nn;  // the point of the plane nearest the origin
  return point_surface_impl(p, nn, origin, nullptr, sense, max_angle, bands);
}

inline PointContactRef brute_force_point_triangle(kern::Vec3 p, kern::Vec3 n0, kern::Vec3 n1,
                                                  kern::Vec3 n2, double sense, double max_angle,
                                                  const Bands& bands = {}) {
  const RVec tri[3] = {widen(n0), widen(n1), widen(n2)};
  const RVec normal = cross(tri[1] - tri[0], tri[2] - tri[0]);
  Real longest = 0;
  for (int i = 0; i < 3; ++i) longest = std::max(longest, length(tri[(i + 1) % 3] - tri[i]));
  if (!(length(normal) > 1e-12L * longest * longest)) return {};  // no area: nothing to hit
  return point_surface_impl(p, normal, tri[0], tri, sense, max_angle, bands);
}

// Fixed point q against a triangle that turns by sense * theta. Formulated in the fixed frame on
// purpose (the triangle's corners are turned, not the point), so that it checks the kernel's
// "same call with -sense" rule instead of assuming it. The reported point is q expressed in the
// triangle's own (unturned) frame.
inline PointContactRef brute_force_fixed_point_moving_triangle(kern::Vec3 q_in, kern::Vec3 n0,
                                                               kern::Vec3 n1, kern::Vec3 n2,
                                                               double sense, double max_angle,
                                                               const Bands& bands = {}) {
  PointContactRef r;
  const RVec q = widen(q_in);
  const RVec tri[3] = {widen(n0), widen(n1), widen(n2)};
  // Edges are taken in long double before turning: turning is linear, and a double difference
  // of two turned corners far from the axis would lose digits to cancellation.
  const BVec qb(q), t0(tri[0]), e1(tri[1] - tri[0]), e2(tri[2] - tri[0]);
  const Real sg = sense;
  Real scale = length(q), longest = 0;
  for (int i = 0; i < 3; ++i) {
    scale = std::max(scale, length(tri[i]));
    longest = std::max(longest, length(tri[(i + 1) % 3] - tri[i]));
  }
  const RVec normal0 = cross(tri[1] - tri[0], tri[2] - tri[0]);
  if (!(length(normal0) > 1e-12L * longest * longest)) return r;
  const Real rho = std::hypot(q.x, q.y);
  if (!(rho > 0)) return r;
  // Signed distance of q from the turned triangle's plane.
  auto dist_cs = [&](auto c, auto s) {
    using T = decltype(c);
    const T sn = T(sg) * s;
    const auto a = turned(t0.pick<T>(), c, sn);
    const auto nrm = cross(turned(e1.pick<T>(), c, sn), turned(e2.pick<T>(), c, sn));
    return dot(nrm, qb.pick<T>() - a) / length(nrm);
  };
  auto dist = [&](Real theta) { return dist_cs(std::cos(theta), std::sin(theta)); };
  auto classify = [&](Real theta, int direction, Real& uncertainty) {
    const Real c = std::cos(theta), s = sg * std::sin(theta);
    RVec t[3];
    for (int i = 0; i < 3; ++i) t[i] = turned(tri[i], c, s);
    const RVec u = cross(t[1] - t[0], t[2] - t[0]);
    Real lam[3];
    for (int i = 0; i < 3; ++i) {
      const RVec a = t[(i + 1) % 3], b = t[(i + 2) % 3], o = t[i];
      lam[i] = dot(cross(b - a, q - a), u) / dot(cross(b - a, o - a), u);
    }
    const Real margin = std::min({lam[0], lam[1], lam[2]});
    if (margin < -bands.param) return Verdict::kSkip;
    r.point = turned(q, c, -s);
    r.s = lam[1];
    r.t = lam[2];
    r.margin = margin;
    r.transversality = crossing_sine(dist, theta, rho);
    r.conditioning = scale / (rho * r.transversality);
    uncertainty = bands.angle + 1e-14L * r.conditioning;
    if (r.transversality < bands.tangent) {
      r.reason = "near-tangent crossing";
      return Verdict::kAmbiguous;
    }
    if (direction > 0) return Verdict::kSkip;
    if (margin <= bands.param) {
      r.reason = "crossing on the triangle boundary";
      return Verdict::kAmbiguous;
    }
    return Verdict::kHit;
  };
  // The distance of q from the turned plane equals that of q turned back from the fixed plane:
  // |f''| <= rho.
  r.event = first_event(dist_cs, max_angle, scale, rho, classify, bands);
  if (r.event.ambiguous && *r.reason) r.event.reason = r.reason;
  return r;
}

// ---------------------------------------------------------------------------------------------
// Edge - edge

struct EdgeContactRef {
  Event event;
  RVec point;                // on the fixed segment, at the hit
  Real s = 0, t = 0;         // closest-point parameters on the moving / fixed segment
  Real margin = 0;           // min(s, 1 - s, t, 1 - t) at the hit
  Real transversality = 0;   // |sine| between the velocity and the line normal at the hit
  Real line_sine = 0;        // sine between the two lines at the hit
  Real conditioning = 0;     // as for PointContactRef
  const char* reason = "";
};

inline EdgeContactRef brute_force_edge_edge(kern::Vec3 m0_in, kern::Vec3 m1_in, kern::Vec3 n0_in,
                                            kern::Vec3 n1_in, kern::Vec3 bn_in, double sense,
                                            double max_angle, const Bands& bands = {}) {
  EdgeContactRef r;
  const RVec m0 = widen(m0_in), m1 = widen(m1_in), n0 = widen(n0_in), n1 = widen(n1_in);
  const RVec bn = widen(bn_in);
  const RVec n10 = n1 - n0;
  const Real lm = length(m1 - m0), ln = length(n10), lbn = length(bn);
  if (!(lm > 0) || !(ln > 0)) return r;
  const Real scale = std::max({length(m0), length(m1), length(n0), length(n1)});
  const Real sg = sense;
  const BVec m0b(m0), m10b(m1 - m0), n0b(n0), n10b(n10);

  // orient3d(m0', m1', n0, n1) = (m0' - n0) . ((m1' - m0') x n10): zero when the lines meet.
  // m1' - m0' is m10 turned (turning is linear; the difference of the turned ends would lose
  // digits to cancellation far from the axis).
  auto g_cs = [&](auto c, auto s) {
    using T = decltype(c);
    const T sn = T(sg) * s;
    const auto a = turned(m0b.pick<T>(), c, sn), e = turned(m10b.pick<T>(), c, sn);
    return dot(a - n0b.pick<T>(), cross(e, n10b.pick<T>()));
  };
  auto g = [&](Real theta) { return g_cs(std::cos(theta), std::sin(theta)); };

  auto classify = [&](Real theta, int direction, Real& uncertainty) {
    const Real c = std::cos(theta), s = sg * std::sin(theta);
    const RVec a = turned(m0, c, s), e = turned(m1 - m0, c, s);
    const RVec w = a - n0;
    const RVec d = cross(e, n10);
    const Real dl = length(d);
    const Real line_sine = dl / (lm * ln);
    r.line_sine = line_sine;
    if (!(line_sine > 1e-12L)) {
      // Parallel at this angle: a contact only if the lines (nearly) coincide.
      const Real apart = length(cross(w, n10)) / ln;
      if (apart > bands.gap * scale) return Verdict::kSkip;
      r.reason = "parallel lines at the crossing";
      return Verdict::kAmbiguous;
    }
    // Closest points of the two lines (they meet here, up to the bisection's accuracy). Where
    // along them they meet is uncertain by about 1e-16 / line_sine in double: widen the band.
    const Real ee = dot(e, e), en = dot(e, n10), nn = dot(n10, n10);
    const Real we = dot(w, e), wn = dot(w, n10);
    const Real den = ee * nn - en * en;
    const Real sp = (en * wn - nn * we) / den;
    const Real tp = (ee * wn - en * we) / den;
    const Real margin = std::min({sp, 1 - sp, tp, 1 - tp});
    const Real band = bands.param + 1e-14L / line_sine;
    if (margin < -band) return Verdict::kSkip;
    const RVec cpt = n0 + tp * n10;
    const Real rc = std::hypot(cpt.x, cpt.y);
    r.point = cpt;
    r.s = sp;
    r.t = tp;
    r.margin = margin;
    if (!(rc > bands.gap * scale)) {
      r.reason = "contact on the axis";
      return Verdict::kAmbiguous;
    }
    if (line_sine < bands.parallel) {
      r.reason = "nearly parallel lines at the crossing";
      return Verdict::kAmbiguous;
    }
    // The kernel's normal (a double cross product of nearly parallel directions) is off by about
    // 1e-16 / line_sine: widen the sign decisions by as much.
    const Real slack = 1e-15L / line_sine;
    const Real side = dot(d, bn);
    if (!(std::fabs(side) > (bands.orientation + slack) * dl * lbn)) {
      r.reason = "line normal perpendicular to bn";
      return Verdict::kAmbiguous;
    }
    // g = (distance along the unit normal) * |d|; its rate is v . d.
    const Real sine = crossing_sine(g, theta, rc) / dl;
    r.transversality = sine;
    r.conditioning = scale / (rc * sine);
    uncertainty = bands.angle + 1e-14L * r.conditioning;
    if (sine < bands.tangent + slack) {
      r.reason = "near-tangent crossing";
      return Verdict::kAmbiguous;
    }
    // sigma * g is the distance on bn's side; it decreasing through zero is moving in.
    const int sigma = side > 0 ? 1 : -1;
    if (sigma * direction > 0) return Verdict::kSkip;
    if (margin <= band) {
      r.reason = "crossing at a segment end";
      return Verdict::kAmbiguous;
    }
    return Verdict::kHit;
  };
  // g is a trigonometric polynomial of degree 2 in theta with terms up to 2 scale lm ln:
  // |g''| <= 8 scale lm ln.
  r.event = first_event(g_cs, max_angle, 2 * scale * lm * ln, 8 * scale * lm * ln, classify,
                        bands);
  if (r.event.ambiguous && *r.reason) r.event.reason = r.reason;
  return r;
}

}  // namespace s3d::ref::rot

// Batched twins of the rotation kernels (rotation_contact.h): many feature pairs per call, laid
// out as structure-of-arrays lanes, for the rotation sweep's blocks of gathered pairs.
//
// Two passes, as the vertical batched kernels:
//  1. a branch-free filter over all lanes, written so that it vectorises: it repeats the scalar
//     kernel's own early exits with the very same expressions (so those verdicts are the scalar
//     kernel's, bit for bit), then locates the contact candidates without trigonometry (the
//     crossing points of A cos psi + B sin psi = C from the angle-addition formulas, the roots of
//     the radius quadratic) and rejects a lane only when every candidate is clearly outside its
//     feature, clearly behind the turn or beyond max_angle, or (point-triangle) clearly moving out
//     of the surface. "Clearly" is a margin far above what separates the trig-free estimate from
//     the scalar kernel's trig evaluation (docs/kernels.md derives it); near-tangent crossings,
//     slivers, features near the axis and every special case of the scalar kernel (parallel,
//     planar, equal distance, linear) are never rejected;
//  2. the scalar kernel on the surviving lanes.
// So a lane's result is the scalar kernel's result by construction: pass 1 only decides which
// lanes need not be evaluated, and it may only drop lanes the scalar kernel misses. The tests run
// both on the kernel test corpus and on pairs recorded from real sweeps and require equality.
//
// Padding: a lane of zeros is inert (a point on the axis, a triangle or segment of zero size)
// and is rejected by pass 1, so a block can be filled to a fixed width without lane tests.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>

#include "kernels/rotation_contact.h"
#include "kernels/simd_isa.h"
#include "kernels/tolerances.h"
#include "kernels/vec3.h"

namespace s3d::kern {

// Lane i: moving point (px, py, pz)[i] against the triangle (a, b, c)[i], counter-clockwise seen
// from outside. For a fixed point against a moving triangle the roles swap and sense flips, as
// for the scalar kernel.
struct PointTriangleLanes {
  const double *px, *py, *pz;
  const double *ax, *ay, *az, *bx, *by, *bz, *cx, *cy, *cz;
};

// Lane i: moving segment m0-m1 against the fixed segment n0-n1, bn pointing out of the fixed
// solid at its edge (as for rotation_edge_edge).
struct EdgeEdgeLanes {
  const double *m0x, *m0y, *m0z, *m1x, *m1y, *m1z;
  const double *n0x, *n0y, *n0z, *n1x, *n1y, *n1z;
  const double *bnx, *bny, *bnz;
};

// The first contact of a batch: the smallest angle over the lanes, and the lowest lane that has
// it (kNoLane when no lane hits).
inline constexpr std::size_t kNoLane = static_cast<std::size_t>(-1);
struct BatchFirst {
  double angle = kNoAngle;
  std::size_t lane = kNoLane;
};

namespace batch_detail {

// Margins of pass 1: kernels/tolerances.h (kBatch*).
inline constexpr double kBaryMargin = kBatchBaryMargin;
inline constexpr double kAngleMargin = kBatchAngleMargin;
inline constexpr double kEdgeAngleMargin = kBatchEdgeAngleMargin;
inline constexpr double kMissBand = kBatchMissBand;
inline constexpr double kTangentBand = kBatchTangentBand;
inline constexpr double kRootConditioning = kBatchRootConditioning;
inline constexpr double kSliverRel = kBatchSliverRel;
inline constexpr double kParallelBand = kBatchParallelBand;
inline constexpr double kFlatBand = kBatchFlatBand;
inline constexpr double kLinearBand = kBatchLinearBand;
inline constexpr double kAxialGapRel = kBatchAxialGapRel;
inline constexpr double kNearAxisRel2 = kBatchNearAxisRel2;

// Forced inline, as are the loops' candidate lambdas (S3D_LAMBDA_INLINE): a call left in a loop
// body stops GCC from vectorising it ("control flow in loop"), and in a large translation unit its
// inlining budget runs out before these small functions are inlined.
#define S3D_LAMBDA_INLINE __attribute__((always_inline))
inline __attribute__((always_inline)) double mask(bool c) { return c ? 1.0 : 0.0; }

}  // namespace batch_detail

// Pass 1 for point-triangle lanes: keep[i] = 0 where the scalar kernel certainly returns no hit,
// 1 where it must be evaluated. Conditions are carried as 0/1 doubles (AND as a product, OR as a
// max): that is the form GCC vectorises.
namespace batch_detail {

// The loop of rotation_point_triangle_filter, with restrict-qualified pointer parameters (GCC
// only trusts restrict on parameters; without it, it would have to check the 13 arrays for
// overlap at run time and gives up vectorising).
//
// Rejected (certainly no hit in the scalar kernel, derivations in docs/kernels.md):
//  - a zero-area triangle (the scalar kernel's own test);
//  - the point's circle clearly misses the plane: |C| > (1 + 5e-7) sqrt(A^2 + B^2), where the
//    scalar kernel needs |C| / sqrt(A^2 + B^2) <= 1 + 1e-12;
//  - or each of the two crossings is clearly outside the triangle (barycentric margin 1e-6),
//    clearly moving out of the face (v . n >= -kApproachSine / 2 |v| |n|), or clearly not on the
//    turn [0, max_angle] (sine and cosine margin 1e-6).
// Kept for the scalar kernel whatever the estimates say: a circle (almost) parallel to the plane
// (|N_xy| <= 1.4e-10 |N|), near-tangent crossings (1 - |cos alpha| < 1e-6), and slivers (height
// below 1e-5 of the distance from the axis), where the estimates lose their margin.
S3D_LOOP_BODY void point_triangle_filter_loop(const double* __restrict lpx, const double* __restrict lpy,
                                       const double* __restrict lpz, const double* __restrict lax,
                                       const double* __restrict lay, const double* __restrict laz,
                                       const double* __restrict lbx, const double* __restrict lby,
                                       const double* __restrict lbz, const double* __restrict lcx,
                                       const double* __restrict lcy, const double* __restrict lcz,
                                       double* __restrict out, std::size_t n, double sense, double max_angle) {
  const double bounded = mask(max_angle < std::numbers::pi);
  const double cos_max = std::cos(bounded != 0.0 ? max_angle : 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const double px = lpx[i], py = lpy[i], pz = lpz[i];
    const double ax = lax[i], ay = lay[i], az = laz[i];
    const double e1x = lbx[i] - ax, e1y = lby[i] - ay, e1z = lbz[i] - az;
    const double e2x = lcx[i] - ax, e2y = lcy[i] - ay, e2z = lcz[i] - az;
    const double nx = e1y * e2z - e1z * e2y, ny = e1z * e2x - e1x * e2z, nz = e1x * e2y - e1y * e2x;
    const double nn = nx * nx + ny * ny + nz * nz;
    const double nxy2 = nx * nx + ny * ny;
    const double rho2 = px * px + py * py;
    const double rhs = (nx * ax + ny * ay + nz * az) - nz * pz;  // C / rho of A cos psi + B sin psi = C
    const double misses = mask(rhs * rhs > (1.0 + kMissBand) * (rho2 * nxy2));
    const double parallel = mask(nxy2 <= kParallelBand * nn);
    const double rho = std::sqrt(rho2), nxy = std::sqrt(nxy2);
    // Crossing points without trig: psi = beta -/+ alpha, cos beta = N_x / |N_xy|,
    // sin beta = N_y / |N_xy|, cos alpha = C / (rho |N_xy|).
    const double inv = 1.0 / nxy;
    const double cbeta = nx * inv, sbeta = ny * inv;
    const double kc = std::min(std::max(rhs / (rho * nxy), -1.0), 1.0);
    const double sa = std::sqrt(std::max(0.0, 1.0 - kc * kc));
    const double e1e1 = e1x * e1x + e1y * e1y + e1z * e1z, e2e2 = e2x * e2x + e2y * e2y + e2z * e2z;
    const double tangent = mask(1.0 - std::fabs(kc) < kTangentBand);
    const double sliver = mask(nn < kSliverRel * rho2 * (e1e1 + e2e2));
    const double approach_limit = 0.25 * kApproachSine * kApproachSine * rho2 * nn;
    // A crossing is a candidate if it lies on the triangle, the point moves into the face there,
    // and it is on the turn. sgn = 1: psi = beta - alpha; -1: beta + alpha.
    auto candidate = [&](double sgn) S3D_LAMBDA_INLINE {
      const double cpsi = cbeta * kc + sgn * sbeta * sa, spsi = sbeta * kc - sgn * cbeta * sa;
      const double qx = rho * cpsi, qy = rho * spsi;
      // Barycentric coordinates of q times nn (A.42/A.43 in vector form).
      const double dx = qx - ax, dy = qy - ay, dz = pz - az;
      const double c1x = dy * e2z - dz * e2y, c1y = dz * e2x - dx * e2z, c1z = dx * e2y - dy * e2x;
      const double c2x = e1y * dz - e1z * dy, c2y = e1z * dx - e1x * dz, c2z = e1x * dy - e1y * dx;
      const double u = c1x * nx + c1y * ny + c1z * nz, v = c2x * nx + c2y * ny + c2z * nz;
      const double m = kBaryMargin * nn;
      const double inside = mask(u >= -m) * mask(v >= -m) * mask(u + v <= nn + m);
      // Shadow rule: the scalar kernel needs v . n < -kApproachSine |v| |n|, |v| = rho.
      const double vn = sense * (-qy * nx + qx * ny);
      const double approaching = mask(vn <= 0.0) * mask(vn * vn >= approach_limit);
      // On the turn: sine and cosine of the angle from p to q, times rho.
      const double sin_t = sense * (px * spsi - py * cpsi), cos_t = px * cpsi + py * spsi;
      const double outside = bounded * std::max(mask(sin_t < -kAngleMargin * rho),
                                                mask(cos_t < (cos_max - kAngleMargin) * rho));
      return inside * approaching * (1.0 - outside);
    };
    const double special = 1.0 - (1.0 - parallel) * (1.0 - tangent) * (1.0 - sliver);
    const double any = std::max(special, std::max(candidate(1.0), candidate(-1.0)));
    out[i] = mask(nn > 0.0) * (1.0 - misses) * any;
  }
}

// The loop compiled for each instruction set (simd_isa.h).
S3D_ISA_BASELINE inline void point_triangle_filter_baseline(const double* __restrict px, const double* __restrict py, const double* __restrict pz, const double* __restrict ax, const double* __restrict ay, const double* __restrict az, const double* __restrict bx, const double* __restrict by, const double* __restrict bz, const double* __restrict cx, const double* __restrict cy, const double* __restrict cz, double* __restrict out, std::size_t n, double sense, double max_angle) {
  point_triangle_filter_loop(px, py, pz, ax, ay, az, bx, by, bz, cx, cy, cz, out, n, sense, max_angle);
}
S3D_TARGET_AVX2 inline void point_triangle_filter_avx2(const double* __restrict px, const double* __restrict py, const double* __restrict pz, const double* __restrict ax, const double* __restrict ay, const double* __restrict az, const double* __restrict bx, const double* __restrict by, const double* __restrict bz, const double* __restrict cx, const double* __restrict cy, const double* __restrict cz, double* __restrict out, std::size_t n, double sense, double max_angle) {
  point_triangle_filter_loop(px, py, pz, ax, ay, az, bx, by, bz, cx, cy, cz, out, n, sense, max_angle);
}
S3D_TARGET_AVX512 inline void point_triangle_filter_avx512(const double* __restrict px, const double* __restrict py, const double* __restrict pz, const double* __restrict ax, const double* __restrict ay, const double* __restrict az, const double* __restrict bx, const double* __restrict by, const double* __restrict bz, const double* __restrict cx, const double* __restrict cy, const double* __restrict cz, double* __restrict out, std::size_t n, double sense, double max_angle) {
  point_triangle_filter_loop(px, py, pz, ax, ay, az, bx, by, bz, cx, cy, cz, out, n, sense, max_angle);
}

}  // namespace batch_detail

inline void rotation_point_triangle_filter(const PointTriangleLanes& in, std::size_t n, double sense,
                                           double max_angle, double* keep, Isa isa = Isa::baseline) {
  auto* loop = isa_pick(isa, batch_detail::point_triangle_filter_baseline, batch_detail::point_triangle_filter_avx2, batch_detail::point_triangle_filter_avx512);
  loop(in.px, in.py, in.pz, in.ax, in.ay, in.az, in.bx, in.by, in.bz, in.cx, in.cy, in.cz, keep, n, sense, max_angle);
}

namespace batch_detail {

// The loop of rotation_edge_edge_filter. Rejected:
//  - a segment of zero length (the scalar kernel's own test);
//  - segments whose axial (z) ranges are more than 1e-6 of the configuration's size apart (the
//    scalar kernel accepts a meeting only within 1e-7);
//  - a clearly negative discriminant of the radius quadratic: below -1e-6 of the bound T on its
//    terms, where the scalar kernel gives up below -1e-12 of a smaller quantity;
//  - or each root clearly off a segment (parameter margin 1e-6) or clearly not on the turn.
// Kept for the scalar kernel: both edges (almost) in planes z = const, the linear and
// equal-distance cases (|A| <= 1e-10 of the size squared), near-tangent roots (discriminant
// below 1e-10 T) and meetings within 0.1 of an edge length from the axis.
S3D_LOOP_BODY void edge_edge_filter_loop(const double* __restrict lm0x, const double* __restrict lm0y,
                                  const double* __restrict lm0z, const double* __restrict lm1x,
                                  const double* __restrict lm1y, const double* __restrict lm1z,
                                  const double* __restrict ln0x, const double* __restrict ln0y,
                                  const double* __restrict ln0z, const double* __restrict ln1x,
                                  const double* __restrict ln1y, const double* __restrict ln1z,
                                  double* __restrict out, std::size_t n, double sense, double max_angle) {
  const double bounded = mask(max_angle < std::numbers::pi);
  const double cos_max = std::cos(bounded != 0.0 ? max_angle : 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const double m0x = lm0x[i], m0y = lm0y[i], m0z = lm0z[i];
    const double m1x = lm1x[i], m1y = lm1y[i], m1z = lm1z[i];
    const double n0x = ln0x[i], n0y = ln0y[i], n0z = ln0z[i];
    const double n1x = ln1x[i], n1y = ln1y[i], n1z = ln1z[i];
    const double m10x = m1x - m0x, m10y = m1y - m0y, m10z = m1z - m0z;
    const double n10x = n1x - n0x, n10y = n1y - n0y, n10z = n1z - n0z;
    const double lm2 = m10x * m10x + m10y * m10y + m10z * m10z;
    const double ln2 = n10x * n10x + n10y * n10y + n10z * n10z;
    const double mag = std::max(std::max(m0x * m0x + m0y * m0y + m0z * m0z, m1x * m1x + m1y * m1y + m1z * m1z),
                                std::max(n0x * n0x + n0y * n0y + n0z * n0z, n1x * n1x + n1y * n1y + n1z * n1z));
    const double sized = mask(lm2 > 0.0) * mask(ln2 > 0.0);
    const double zgap = std::max(std::min(m0z, m1z) - std::max(n0z, n1z), std::min(n0z, n1z) - std::max(m0z, m1z));
    const double apart = mask(zgap > 0.0) * mask(zgap * zgap > kAxialGapRel * mag);
    const double planar = mask(m10z * m10z <= kFlatBand * lm2) * mask(n10z * n10z <= kFlatBand * ln2);
    // The z constraint solved for the parameter with the larger coefficient (as the scalar
    // kernel does): s = s0 + s1 u, t = t0 + t1 u.
    const double by_s = mask(std::fabs(m10z) >= std::fabs(n10z));
    const double inv = 1.0 / (by_s != 0.0 ? m10z : n10z);
    const double s0 = by_s * ((n0z - m0z) * inv), s1 = by_s * (n10z * inv) + (1.0 - by_s);
    const double t0 = (1.0 - by_s) * ((m0z - n0z) * inv), t1 = (1.0 - by_s) * (m10z * inv) + by_s;
    const double px = m0x + s0 * m10x, py = m0y + s0 * m10y, qx = s1 * m10x, qy = s1 * m10y;
    const double rx = n0x + t0 * n10x, ry = n0y + t0 * n10y, sx = t1 * n10x, sy = t1 * n10y;
    const double pp = px * px + py * py, qq = qx * qx + qy * qy, rr = rx * rx + ry * ry, ss = sx * sx + sy * sy;
    const double qa = qq - ss;
    const double qb = (px * qx + py * qy) - (rx * sx + ry * sy);
    const double qc = pp - rr;
    const double linear = mask(std::fabs(qa) <= kLinearBand * mag);
    // Bound on the size of the discriminant's terms: its rounding error is a few ulps of this.
    const double terms = 2.0 * (pp * qq + rr * ss) + (qq + ss) * (pp + rr);
    const double disc = qb * qb - qa * qc;
    const double no_meeting = (1.0 - planar) * (1.0 - linear) * mask(disc < -kMissBand * terms);
    const double tangent = mask(disc < kRootConditioning * terms);
    const double root = std::sqrt(std::max(disc, 0.0));
    const double q = -(qb + std::copysign(root, qb));
    // A root is a candidate if its (s, t) lie on both segments and the meeting is on the turn.
    auto candidate = [&](double u) S3D_LAMBDA_INLINE {
      const double s = s0 + s1 * u, t = t0 + t1 * u;
      const double in_range = mask(s >= -kBaryMargin) * mask(s <= 1.0 + kBaryMargin) * mask(t >= -kBaryMargin) *
                              mask(t <= 1.0 + kBaryMargin);
      const double sc = std::min(std::max(s, 0.0), 1.0), tc = std::min(std::max(t, 0.0), 1.0);
      const double mx = m0x + sc * m10x, my = m0y + sc * m10y;
      const double cx = n0x + tc * n10x, cy = n0y + tc * n10y;
      const double rm2 = mx * mx + my * my, rc2 = cx * cx + cy * cy;
      const double near_axis = std::max(mask(rm2 < kNearAxisRel2 * lm2), mask(rc2 < kNearAxisRel2 * ln2));
      // Sine and cosine of the angle from m to c, times |m| |c|.
      const double w = std::sqrt(rm2 * rc2);
      const double sin_t = sense * (mx * cy - my * cx), cos_t = mx * cx + my * cy;
      const double outside =
          bounded * std::max(mask(sin_t < -kEdgeAngleMargin * w), mask(cos_t < (cos_max - kEdgeAngleMargin) * w));
      return in_range * std::max(near_axis, 1.0 - outside);
    };
    // (An OR of three masks as 1 - product: std::max of them makes GCC 12 crash when vectorising.)
    const double special = 1.0 - (1.0 - planar) * (1.0 - linear) * (1.0 - tangent);
    const double any = std::max(special, std::max(candidate(q / qa), candidate(qc / q)));
    out[i] = sized * (1.0 - apart) * (1.0 - no_meeting) * any;
  }
}

S3D_ISA_BASELINE inline void edge_edge_filter_baseline(const double* __restrict m0x, const double* __restrict m0y, const double* __restrict m0z, const double* __restrict m1x, const double* __restrict m1y, const double* __restrict m1z, const double* __restrict n0x, const double* __restrict n0y, const double* __restrict n0z, const double* __restrict n1x, const double* __restrict n1y, const double* __restrict n1z, double* __restrict out, std::size_t n, double sense, double max_angle) {
  edge_edge_filter_loop(m0x, m0y, m0z, m1x, m1y, m1z, n0x, n0y, n0z, n1x, n1y, n1z, out, n, sense, max_angle);
}
S3D_TARGET_AVX2 inline void edge_edge_filter_avx2(const double* __restrict m0x, const double* __restrict m0y, const double* __restrict m0z, const double* __restrict m1x, const double* __restrict m1y, const double* __restrict m1z, const double* __restrict n0x, const double* __restrict n0y, const double* __restrict n0z, const double* __restrict n1x, const double* __restrict n1y, const double* __restrict n1z, double* __restrict out, std::size_t n, double sense, double max_angle) {
  edge_edge_filter_loop(m0x, m0y, m0z, m1x, m1y, m1z, n0x, n0y, n0z, n1x, n1y, n1z, out, n, sense, max_angle);
}
S3D_TARGET_AVX512 inline void edge_edge_filter_avx512(const double* __restrict m0x, const double* __restrict m0y, const double* __restrict m0z, const double* __restrict m1x, const double* __restrict m1y, const double* __restrict m1z, const double* __restrict n0x, const double* __restrict n0y, const double* __restrict n0z, const double* __restrict n1x, const double* __restrict n1y, const double* __restrict n1z, double* __restrict out, std::size_t n, double sense, double max_angle) {
  edge_edge_filter_loop(m0x, m0y, m0z, m1x, m1y, m1z, n0x, n0y, n0z, n1x, n1y, n1z, out, n, sense, max_angle);
}

}  // namespace batch_detail

inline void rotation_edge_edge_filter(const EdgeEdgeLanes& in, std::size_t n, double sense,
                                      double max_angle, double* keep, Isa isa = Isa::baseline) {
  auto* loop = isa_pick(isa, batch_detail::edge_edge_filter_baseline, batch_detail::edge_edge_filter_avx2, batch_detail::edge_edge_filter_avx512);
  loop(in.m0x, in.m0y, in.m0z, in.m1x, in.m1y, in.m1z, in.n0x, in.n0y, in.n0z, in.n1x, in.n1y, in.n1z, keep, n, sense,
       max_angle);
}

// Per-lane results, equal to the scalar kernel's on every lane: angle[i] is
// rotation_point_triangle(lane i, sense, max_angle).angle. `keep` is scratch of n doubles.
inline void rotation_point_triangle_batch(const PointTriangleLanes& in, std::size_t n, double sense,
                                          double max_angle, double* angle, double* keep, Isa isa = Isa::baseline) {
  rotation_point_triangle_filter(in, n, sense, max_angle, keep, isa);
  for (std::size_t i = 0; i < n; ++i)
    angle[i] = keep[i] ? rotation_point_triangle({in.px[i], in.py[i], in.pz[i]}, {in.ax[i], in.ay[i], in.az[i]},
                                                 {in.bx[i], in.by[i], in.bz[i]}, {in.cx[i], in.cy[i], in.cz[i]},
                                                 sense, max_angle)
                             .angle
                       : kNoAngle;
}

inline void rotation_edge_edge_batch(const EdgeEdgeLanes& in, std::size_t n, double sense,
                                     double max_angle, double* angle, double* keep, Isa isa = Isa::baseline) {
  rotation_edge_edge_filter(in, n, sense, max_angle, keep, isa);
  for (std::size_t i = 0; i < n; ++i)
    angle[i] = keep[i] ? rotation_edge_edge({in.m0x[i], in.m0y[i], in.m0z[i]}, {in.m1x[i], in.m1y[i], in.m1z[i]},
                                            {in.n0x[i], in.n0y[i], in.n0z[i]}, {in.n1x[i], in.n1y[i], in.n1z[i]},
                                            {in.bnx[i], in.bny[i], in.bnz[i]}, sense, max_angle)
                             .angle
                       : kNoAngle;
}

// First contact over the lanes: min over i of the scalar kernel's angle with this max_angle.
// The surviving lanes are evaluated with the smallest angle found so far as their max_angle,
// which changes no lane's answer below it (each kernel returns its smallest crossing up to
// max_angle), only skips work.
inline BatchFirst rotation_point_triangle_first(const PointTriangleLanes& in, std::size_t n, double sense,
                                                double max_angle, double* keep, Isa isa = Isa::baseline) {
  rotation_point_triangle_filter(in, n, sense, max_angle, keep, isa);
  BatchFirst first;
  double limit = max_angle;
  for (std::size_t i = 0; i < n; ++i) {
    if (!keep[i]) continue;
    const double a = rotation_point_triangle({in.px[i], in.py[i], in.pz[i]}, {in.ax[i], in.ay[i], in.az[i]},
                                             {in.bx[i], in.by[i], in.bz[i]}, {in.cx[i], in.cy[i], in.cz[i]},
                                             sense, limit)
                         .angle;
    if (a < first.angle) {
      first = {a, i};
      limit = a;
    }
  }
  return first;
}

inline BatchFirst rotation_edge_edge_first(const EdgeEdgeLanes& in, std::size_t n, double sense,
                                           double max_angle, double* keep, Isa isa = Isa::baseline) {
  rotation_edge_edge_filter(in, n, sense, max_angle, keep, isa);
  BatchFirst first;
  double limit = max_angle;
  for (std::size_t i = 0; i < n; ++i) {
    if (!keep[i]) continue;
    const double a = rotation_edge_edge({in.m0x[i], in.m0y[i], in.m0z[i]}, {in.m1x[i], in.m1y[i], in.m1z[i]},
                                        {in.n0x[i], in.n0y[i], in.n0z[i]}, {in.n1x[i], in.n1y[i], in.n1z[i]},
                                        {in.bnx[i], in.bny[i], in.bnz[i]}, sense, limit)
                        .angle;
    if (a < first.angle) {
      first = {a, i};
      limit = a;
    }
  }
  return first;
}

}  // namespace s3d::kern

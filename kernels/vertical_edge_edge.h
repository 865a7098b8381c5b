// Vertical edge-edge contact (paper Appendix A.2, eq. A.9-A.21).
//
// Segment m0-m1 moves vertically; segment n0-n1 is fixed. Returns the vertical shift dy of the
// moving segment at which the two touch: the y of the fixed segment minus the y of the moving one
// at the point where their horizontal projections cross (A.15-A.21, signed). As in the point
// kernel, the moving segment's y may be given relative to its grain's CG; the shift is then the
// CG height at contact.
//
// Degenerate input (the paper divides by zero here):
//  - projections parallel (zero determinant of A.17/A.18) and collinear: the segments overlap on
//    an interval of one vertical plane; the gap along it is linear, so the first touch is at an end
//    of the overlap (a vertex over an edge). Parallel but apart: no hit.
//  - a segment vertical (its projection a point): the point must lie on the other projection; the
//    moving segment touches with its lowest end, the fixed one with its highest.
// All of these return the right shift or "no hit", never NaN.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include "kernels/simd_isa.h"
#include "kernels/tolerances.h"
#include "kernels/vec3.h"
#include "kernels/vertical_point_triangle.h"  // kNoShift

namespace s3d::kern {

struct VerticalEdgeEdgeHit {
  double shift = kNoShift;  // y on n0-n1 minus y on m0-m1 where the projections meet
  double s = 0.0, t = 0.0;  // parameters on m0-m1 and n0-n1 of the contact (A.17, A.18)
};

namespace detail {

// Parallel or point-like projections: the contact, if any, lies on the overlap of the two
// projected segments along their common line. Returns the largest shift over that overlap.
inline VerticalEdgeEdgeHit vertical_edge_edge_parallel(Vec3 m0, Vec3 m10, Vec3 n0, Vec3 n10,
                                                       double lateral_tol) {
  VerticalEdgeEdgeHit hit;
  const double lm2 = m10.x * m10.x + m10.z * m10.z;
  const double ln2 = n10.x * n10.x + n10.z * n10.z;
  const Vec3 d = n0 - m0;
  // Common horizontal direction u (unit), taken from the longer projection.
  Vec3 u{};
  if (lm2 >= ln2) {
    const double l = std::sqrt(lm2);
    if (l > lateral_tol) u = {m10.x / l, 0.0, m10.z / l};
  } else {
    const double l = std::sqrt(ln2);
    if (l > lateral_tol) u = {n10.x / l, 0.0, n10.z / l};
  }
  if (u.x == 0.0 && u.z == 0.0) {
    // Both segments vertical: they meet if their (x, z) coincide.
    if (d.x * d.x + d.z * d.z > lateral_tol * lateral_tol) return hit;
    const double n_top = std::max(n0.y, n0.y + n10.y);
    const double m_low = std::min(m0.y, m0.y + m10.y);
    hit.s = (m10.y <= 0.0) ? 1.0 : 0.0;
    hit.t = (n10.y >= 0.0) ? 1.0 : 0.0;
    hit.shift = n_top - m_low;
    return hit;
  }
  // Both projections must lie on one line: lateral offsets of n0 and n1 from the line of u at m0.
  const double off0 = cross_xz(u, d);
  const double off1 = cross_xz(u, d + n10);
  const double offm = cross_xz(u, m10);
  if (std::fabs(off0) > lateral_tol || std::fabs(off1) > lateral_tol ||
      std::fabs(offm) > lateral_tol)
    return hit;
  // Positions along u: moving segment [a0, a1], fixed segment [b0, b1] (unsorted).
  const double a1 = dot_xz(u, m10);
  const double b0 = dot_xz(u, d), b1 = b0 + dot_xz(u, n10);
  const double lo = std::max(std::min(0.0, a1), std::min(b0, b1));
  const double hi = std::min(std::max(0.0, a1), std::max(b0, b1));
  if (lo > hi + lateral_tol) return hit;
  // The shift is linear in the position along u where both segments have extent; where one is a
  // vertical segment (zero extent) it takes its lowest (moving) or highest (fixed) point.
  auto shift_at = [&](double lambda, double& s, double& t) {
    double ym, yn;
    if (std::fabs(a1) > lateral_tol) {
      s = std::clamp(lambda / a1, 0.0, 1.0);
      ym = m0.y + s * m10.y;
    } else {
      s = (m10.y <= 0.0) ? 1.0 : 0.0;
      ym = std::min(m0.y, m0.y + m10.y);
    }
    if (std::fabs(b1 - b0) > lateral_tol) {
      t = std::clamp((lambda - b0) / (b1 - b0), 0.0, 1.0);
      yn = n0.y + t * n10.y;
    } else {
      t = (n10.y >= 0.0) ? 1.0 : 0.0;
      yn = std::max(n0.y, n0.y + n10.y);
    }
    return yn - ym;
  };
  double s_lo, t_lo, s_hi, t_hi;
  const double shift_lo = shift_at(std::min(lo, hi), s_lo, t_lo);
  const double shift_hi = shift_at(std::max(lo, hi), s_hi, t_hi);
  if (shift_lo >= shift_hi) {
    hit = {shift_lo, s_lo, t_lo};
  } else {
    hit = {shift_hi, s_hi, t_hi};
  }
  return hit;
}

}  // namespace detail

// Scalar reference form.
inline VerticalEdgeEdgeHit vertical_edge_edge(Vec3 m0, Vec3 m1, Vec3 n0, Vec3 n1) {
  const Vec3 m10 = m1 - m0;
  const Vec3 n10 = n1 - n0;
  const double det = cross_xz(m10, n10);
  // |det| = |m10_xz| |n10_xz| sin(angle); compared squared to spare two square roots per pair.
  const double lm2 = m10.x * m10.x + m10.z * m10.z;
  const double ln2 = n10.x * n10.x + n10.z * n10.z;
  if (!(det * det > (kParallelSine * kParallelSine) * (lm2 * ln2))) {
    const double lateral_tol = kParallelSine * (norm(m10) + norm(n10));
    return detail::vertical_edge_edge_parallel(m0, m10, n0, n10, lateral_tol);
  }
  VerticalEdgeEdgeHit hit;
  const Vec3 d = n0 - m0;
  // A.17 and A.18 as numerators over det; the range tests are multiplied through by |det| so
  // that a miss costs no division (the batched twin uses the same expressions).
  const double s_num = cross_xz(d, n10), t_num = cross_xz(d, m10);
  const double sign = det > 0.0 ? 1.0 : -1.0, abs_det = sign * det;
  const double sa = sign * s_num, ta = sign * t_num;
  const double lo = -kParamSlack * abs_det, hi = (1.0 + kParamSlack) * abs_det;
  if (sa < lo || sa > hi || ta < lo || ta > hi) return hit;
  hit.s = s_num / det;
  hit.t = t_num / det;
  // A.19-A.21, signed: y on n0-n1 minus y on m0-m1 at the crossing.
  hit.shift = (n0.y - m0.y) + (t_num * n10.y - s_num * m10.y) / det;
  return hit;
}

// Flat structure-of-arrays view of segments: segment i runs from (x0[i], y0[i], z0[i]) to
// (x1[i], y1[i], z1[i]).
struct SegmentSoA {
  const double *x0, *y0, *z0, *x1, *y1, *z1;
};

// Batched twin: one moving segment against n fixed segments, in two passes. The first is
// branch-free and vectorises: it applies the scalar form's own miss tests (same expressions, so
// the same verdicts) and writes kNoShift for clear misses and a quiet-NaN marker for every other
// lane. The second finishes the marked lanes (hits, and the rare parallel cases) with the scalar
// form. Most pairs that survive preselection still miss, so the divisions are only paid for
// hits; the result equals the scalar form bit for bit and no NaN is ever returned.
namespace detail {

// The first pass, compiled for each instruction set (simd_isa.h).
S3D_LOOP_BODY void vertical_edge_edge_filter(Vec3 m0, Vec3 m1, const double* __restrict x0,
                                             const double* __restrict z0, const double* __restrict x1,
                                             const double* __restrict z1, std::size_t n, double* __restrict out) {
  const double m10x = m1.x - m0.x, m10z = m1.z - m0.z;
  const double lm2 = m10x * m10x + m10z * m10z;
  const double marker = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < n; ++i) {
    const double n10x = x1[i] - x0[i], n10z = z1[i] - z0[i];
    const double det = m10x * n10z - m10z * n10x;
    const double ln2 = n10x * n10x + n10z * n10z;
    const bool regular = det * det > (kParallelSine * kParallelSine) * (lm2 * ln2);
    const double dx = x0[i] - m0.x, dz = z0[i] - m0.z;
    const double s_num = dx * n10z - dz * n10x, t_num = dx * m10z - dz * m10x;
    const double sign = det > 0.0 ? 1.0 : -1.0, abs_det = sign * det;
    const double sa = sign * s_num, ta = sign * t_num;
    const double lo = -kParamSlack * abs_det, hi = (1.0 + kParamSlack) * abs_det;
    // Bitwise | and & (not || and &&): no short-circuit branches.
    const bool miss = regular & ((sa < lo) | (sa > hi) | (ta < lo) | (ta > hi));
    out[i] = miss ? kNoShift : marker;
  }
}
S3D_ISA_BASELINE inline void vertical_edge_edge_filter_baseline(Vec3 m0, Vec3 m1, const double* __restrict x0, const double* __restrict z0,
                                               const double* __restrict x1, const double* __restrict z1, std::size_t n,
                                               double* __restrict out) {
  vertical_edge_edge_filter(m0, m1, x0, z0, x1, z1, n, out);
}
S3D_TARGET_AVX2 inline void vertical_edge_edge_filter_avx2(Vec3 m0, Vec3 m1, const double* __restrict x0,
                                                           const double* __restrict z0, const double* __restrict x1,
                                                           const double* __restrict z1, std::size_t n,
                                                           double* __restrict out) {
  vertical_edge_edge_filter(m0, m1, x0, z0, x1, z1, n, out);
}
S3D_TARGET_AVX512 inline void vertical_edge_edge_filter_avx512(Vec3 m0, Vec3 m1, const double* __restrict x0,
                                                           const double* __restrict z0, const double* __restrict x1,
                                                           const double* __restrict z1, std::size_t n,
                                                           double* __restrict out) {
  vertical_edge_edge_filter(m0, m1, x0, z0, x1, z1, n, out);
}

}  // namespace detail

inline void vertical_edge_edge_batch(Vec3 m0, Vec3 m1, const SegmentSoA& seg, std::size_t n, double* out,
                                     Isa isa = Isa::baseline) {
  isa_pick(isa, detail::vertical_edge_edge_filter_baseline, detail::vertical_edge_edge_filter_avx2, detail::vertical_edge_edge_filter_avx512)(
      m0, m1, seg.x0, seg.z0, seg.x1, seg.z1, n, out);
  const double *x0 = seg.x0, *y0 = seg.y0, *z0 = seg.z0, *x1 = seg.x1, *y1 = seg.y1, *z1 = seg.z1;
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isnan(out[i])) continue;
    out[i] = vertical_edge_edge(m0, m1, {x0[i], y0[i], z0[i]}, {x1[i], y1[i], z1[i]}).shift;
  }
}

}  // namespace s3d::kern

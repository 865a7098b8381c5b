// Vertical point-triangle contact (paper Appendix A.1, eq. A.1-A.8).
//
// Given a point p and a triangle (n0, n1, n2), find the vertical shift dy such that p + dy * y
// lies on the triangle. The grain that moves is the caller's business: for a falling vertex over
// a settled triangle the drop is -dy; for a settled vertex under a falling triangle the falling
// grain's shift is -(returned dy) (call with the roles swapped and negate).
//
// Working with shifts rather than distances lets the caller pass the moving feature's y relative
// to its grain's centre of gravity: the result is then the CG height at contact, independent of
// where the grain was dropped from (that is what makes packs reproducible to the last bit).
//
// Degenerate input: a triangle seen edge-on from above (vertical face, zero denominator of A.5 and
// A.6) or a sliver has no interior to land on; it returns "no hit" and its contacts are found by
// the edge-edge kernel and the point kernels of its non-vertical neighbours. Points on an edge or a
// vertex (s = 0, s + t = 1) are inside: the test is inclusive by kParamSlack.
#pragma once

#include <cmath>
#include <cstddef>
#include <limits>

#include "kernels/simd_isa.h"
#include "kernels/tolerances.h"
#include "kernels/vec3.h"

namespace s3d::kern {

// Shift returned when there is no contact. -inf keeps max-reductions branch-free.
inline constexpr double kNoShift = -std::numeric_limits<double>::infinity();

struct VerticalPointTriangleHit {
  double shift = kNoShift;  // y_T(p.x, p.z) - p.y, or kNoShift
  double s = 0.0, t = 0.0;  // barycentric coordinates along n1 - n0 and n2 - n0 (eq. A.5, A.6)
};

// Scalar reference form. Cramer's rule on the horizontal projection (A.3-A.6) with the
// determinant tested first, then the height of the triangle plane above (x, z) of p (A.7).
inline VerticalPointTriangleHit vertical_point_triangle(Vec3 p, Vec3 n0, Vec3 n1, Vec3 n2) {
  const Vec3 n10 = n1 - n0;
  const Vec3 n20 = n2 - n0;
  const double det = cross_xz(n10, n20);  // = denominator of A.5 (up to sign) and of A.6
  VerticalPointTriangleHit hit;
  // Projected double area against the squared edge lengths: ~0 for a vertical face or a sliver,
  // and (unlike the sine of the angle at n0) the same verdict for every order of the corners.
  if (!(std::fabs(det) > kParallelSine * (norm2(n10) + norm2(n20)))) return hit;
  const Vec3 d = p - n0;
  // A.5 and A.6 as numerators over det; the inside tests are multiplied through by |det| so that
  // a miss costs no division (the batched twin uses the same expressions).
  const double s_num = cross_xz(d, n20), t_num = cross_xz(n10, d);
  const double sign = det > 0.0 ? 1.0 : -1.0, abs_det = sign * det;
  const double sa = sign * s_num, ta = sign * t_num;
  if (sa < -kParamSlack * abs_det || ta < -kParamSlack * abs_det ||
      sa + ta > (1.0 + kParamSlack) * abs_det)
    return hit;
  hit.s = s_num / det;
  hit.t = t_num / det;
  hit.shift = (n0.y - p.y) + (s_num * n10.y + t_num * n20.y) / det;  // A.7, A.8 (signed)
  return hit;
}

// Flat structure-of-arrays view of triangles: corner k of triangle i is (xk[i], yk[i], zk[i]).
struct TriangleSoA {
  const double *x0, *y0, *z0, *x1, *y1, *z1, *x2, *y2, *z2;
};

// Batched twin: the shift of one point onto each of n triangles, written to out[i] (kNoShift for
// no hit). Two passes, as in vertical_edge_edge_batch: a branch-free, vectorised pass applies the
// scalar form's miss tests (same expressions, same verdicts) and marks the rest with a quiet NaN;
// the scalar form then finishes the marked lanes. Equal to the scalar form bit for bit.
namespace detail {

// The first pass, compiled for each instruction set (simd_isa.h).
S3D_LOOP_BODY void vertical_point_triangle_filter(Vec3 p, const double* __restrict x0, const double* __restrict y0, const double* __restrict z0, const double* __restrict x1, const double* __restrict y1, const double* __restrict z1, const double* __restrict x2, const double* __restrict y2, const double* __restrict z2, std::size_t n, double* __restrict out) {
  const double marker = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < n; ++i) {
    const double n10x = x1[i] - x0[i], n10y = y1[i] - y0[i], n10z = z1[i] - z0[i];
    const double n20x = x2[i] - x0[i], n20y = y2[i] - y0[i], n20z = z2[i] - z0[i];
    const double det = n10x * n20z - n10z * n20x;
    const double len2 = (n10x * n10x + n10y * n10y + n10z * n10z) +
                        (n20x * n20x + n20y * n20y + n20z * n20z);
    const bool degenerate = !(std::fabs(det) > kParallelSine * len2);
    const double dx = p.x - x0[i], dz = p.z - z0[i];
    const double s_num = dx * n20z - dz * n20x, t_num = n10x * dz - n10z * dx;
    const double sign = det > 0.0 ? 1.0 : -1.0, abs_det = sign * det;
    const double sa = sign * s_num, ta = sign * t_num;
    // Bitwise | (not ||): no short-circuit branches, so the loop vectorises.
    const bool miss = degenerate | (sa < -kParamSlack * abs_det) | (ta < -kParamSlack * abs_det) |
                      (sa + ta > (1.0 + kParamSlack) * abs_det);
    out[i] = miss ? kNoShift : marker;
  }
}
S3D_ISA_BASELINE inline void vertical_point_triangle_filter_baseline(Vec3 p, const double* __restrict x0, const double* __restrict y0, const double* __restrict z0, const double* __restrict x1, const double* __restrict y1, const double* __restrict z1, const double* __restrict x2, const double* __restrict y2, const double* __restrict z2, std::size_t n, double* __restrict out) { vertical_point_triangle_filter(p, x0, y0, z0, x1, y1, z1, x2, y2, z2, n, out); }
S3D_TARGET_AVX2 inline void vertical_point_triangle_filter_avx2(Vec3 p, const double* __restrict x0, const double* __restrict y0, const double* __restrict z0, const double* __restrict x1, const double* __restrict y1, const double* __restrict z1, const double* __restrict x2, const double* __restrict y2, const double* __restrict z2, std::size_t n, double* __restrict out) { vertical_point_triangle_filter(p, x0, y0, z0, x1, y1, z1, x2, y2, z2, n, out); }
S3D_TARGET_AVX512 inline void vertical_point_triangle_filter_avx512(Vec3 p, const double* __restrict x0, const double* __restrict y0, const double* __restrict z0, const double* __restrict x1, const double* __restrict y1, const double* __restrict z1, const double* __restrict x2, const double* __restrict y2, const double* __restrict z2, std::size_t n, double* __restrict out) { vertical_point_triangle_filter(p, x0, y0, z0, x1, y1, z1, x2, y2, z2, n, out); }

}  // namespace detail

inline void vertical_point_triangle_batch(Vec3 p, const TriangleSoA& tri, std::size_t n, double* out,
                                          Isa isa = Isa::baseline) {
  const double *x0 = tri.x0, *y0 = tri.y0, *z0 = tri.z0, *x1 = tri.x1, *y1 = tri.y1, *z1 = tri.z1,
               *x2 = tri.x2, *y2 = tri.y2, *z2 = tri.z2;
  isa_pick(isa, detail::vertical_point_triangle_filter_baseline, detail::vertical_point_triangle_filter_avx2, detail::vertical_point_triangle_filter_avx512)(
      p, x0, y0, z0, x1, y1, z1, x2, y2, z2, n, out);
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isnan(out[i])) continue;
    out[i] = vertical_point_triangle(p, {x0[i], y0[i], z0[i]}, {x1[i], y1[i], z1[i]},
                                     {x2[i], y2[i], z2[i]})
                 .shift;
  }
}

}  // namespace s3d::kern

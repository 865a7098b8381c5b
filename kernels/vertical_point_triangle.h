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
  const double s = cross_xz(d, n20) / det;  // A.5
  const double t = cross_xz(n10, d) / det;  // A.6
  if (s < -kParamSlack || t < -kParamSlack || s + t > 1.0 + kParamSlack) return hit;
  hit.s = s;
  hit.t = t;
  hit.shift = (n0.y + s * n10.y + t * n20.y) - p.y;  // A.7, A.8 (signed)
  return hit;
}

// Flat structure-of-arrays view of triangles: corner k of triangle i is (xk[i], yk[i], zk[i]).
struct TriangleSoA {
  const double *x0, *y0, *z0, *x1, *y1, *z1, *x2, *y2, *z2;
};

// Batched twin: the shift of one point onto each of n triangles, written to out[i] (kNoShift for
// no hit). Branch-free so the compiler can vectorise it; lanes that fail a test get kNoShift by a
// select, not by an early return. Must agree bit for bit with the scalar form (tests check it).
inline void vertical_point_triangle_batch(Vec3 p, const TriangleSoA& tri, std::size_t n,
                                          double* out) {
  for (std::size_t i = 0; i < n; ++i) {
    const double n10x = tri.x1[i] - tri.x0[i], n10y = tri.y1[i] - tri.y0[i],
                 n10z = tri.z1[i] - tri.z0[i];
    const double n20x = tri.x2[i] - tri.x0[i], n20y = tri.y2[i] - tri.y0[i],
                 n20z = tri.z2[i] - tri.z0[i];
    const double det = n10x * n20z - n10z * n20x;
    const double len2 = (n10x * n10x + n10y * n10y + n10z * n10z) +
                        (n20x * n20x + n20y * n20y + n20z * n20z);
    const double dx = p.x - tri.x0[i], dz = p.z - tri.z0[i];
    const bool regular = std::fabs(det) > kParallelSine * len2;
    const double safe_det = regular ? det : 1.0;
    const double s = (dx * n20z - dz * n20x) / safe_det;
    const double t = (n10x * dz - n10z * dx) / safe_det;
    const bool inside = regular && s >= -kParamSlack && t >= -kParamSlack &&
                        s + t <= 1.0 + kParamSlack;
    const double shift = (tri.y0[i] + s * n10y + t * n20y) - p.y;
    out[i] = inside ? shift : kNoShift;
  }
}

}  // namespace s3d::kern

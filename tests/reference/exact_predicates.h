// Exact orientation predicates for the test references (tests/reference/triangle_intersection.h
// and tests/reference/pack_checker.h). Header-only; shares nothing with the engine.
//
// Why exact: the pack checker decides "do these two closed triangles share a point?" for grains
// that touch by construction (vertex on face, edge on edge, face on face). Those inputs sit
// exactly on the decision boundary, where a plain double evaluation of a determinant returns a
// sign decided by rounding. A checker that can be fooled by rounding cannot be trusted to judge
// the engine, so every sign used by the intersection test comes from here and is the sign of the
// exact real-number determinant of the given doubles.
//
// Method (J. R. Shewchuk, "Adaptive precision floating-point arithmetic and fast robust geometric
// predicates", 1997):
//  1. A floating-point filter: the usual difference-based determinant together with Shewchuk's
//     proven a-priori bound on its rounding error. When |det| exceeds the bound the computed sign
//     is the exact sign and we are done; this is the path taken by almost all inputs.
//  2. Otherwise an exact evaluation with floating-point expansions. The determinant with rows
//     (x, y, z, 1) is expanded into its 24 signed products of three raw coordinates (no
//     differences, so nothing is rounded before the products). Each product is made exact as four
//     doubles (TwoProduct via std::fma, twice) and all of them are summed with Grow-Expansion,
//     which keeps the running sum an exact nonoverlapping expansion. The sign of such an expansion
//     is the sign of its largest-magnitude component. (orient3d first tries a cheaper exact form
//     when the coordinate differences happen to be exact; see orient3d_exact.)
//
// Preconditions (those of Shewchuk's analysis): IEEE double, round to nearest, no intermediate
// overflow or underflow. This holds when every coordinate is zero or of magnitude within
// [1e-80, 1e80] - grain coordinates in millimetres are nowhere near either end. The filter bound
// is proven for separately rounded operations: compile with -ffp-contract=off (the project does;
// see SETTLE3D_FP_FLAGS) and never with -ffast-math, which would also delete the error terms of
// TwoSum. The latter is caught below at compile time.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>

#include "kernels/vec3.h"

#if defined(__FAST_MATH__)
#error "exact_predicates.h needs IEEE semantics: do not compile it with -ffast-math"
#endif

namespace s3d::ref::exact {

using kern::Vec3;

namespace detail {

// Half an ulp of 1.0: the unit roundoff of round-to-nearest double arithmetic.
inline constexpr double kEpsilon = 0x1.0p-53;
// Shewchuk's first-stage error bounds (orient2d: ccwerrboundA, orient3d: o3derrboundA).
inline constexpr double kOrient2dBound = (3.0 + 16.0 * kEpsilon) * kEpsilon;
inline constexpr double kOrient3dBound = (7.0 + 56.0 * kEpsilon) * kEpsilon;

// a + b = s + e exactly (Knuth's TwoSum; no ordering of |a|, |b| required).
inline void two_sum(double a, double b, double& s, double& e) {
  s = a + b;
  const double bv = s - a;
  const double av = s - bv;
  e = (a - av) + (b - bv);
}

// a * b = p + e exactly. The fma computes a*b - p with a single rounding, and that residual is
// itself a double, so it is exact.
inline void two_product(double a, double b, double& p, double& e) {
  p = a * b;
  e = std::fma(a, b, -p);
}

// An exact sum held as a nonoverlapping expansion, components in increasing magnitude, zeros
// removed (Shewchuk's Grow-Expansion with zero elimination). N bounds the number of components;
// adding k doubles to an empty expansion never needs more than k components.
template <std::size_t N>
class Expansion {
 public:
  void add(double b) {
    // Merge b into the expansion from the smallest component up; each TwoSum leaves an exact
    // low part that is kept if nonzero and carries the high part upward.
    std::size_t out = 0;
    double q = b;
    for (std::size_t i = 0; i < size_; ++i) {
      double s, e;
      two_sum(q, c_[i], s, e);
      q = s;
      if (e != 0.0) c_[out++] = e;
    }
    if (q != 0.0 || out == 0) c_[out++] = q;
    size_ = out;
  }

  // Sign of the exact sum: that of the largest-magnitude component (nonoverlapping components
  // mean it outweighs all the others together).
  int sign() const {
    double largest = 0.0;
    for (std::size_t i = 0; i < size_; ++i) {
      if (std::fabs(c_[i]) > std::fabs(largest)) largest = c_[i];
    }
    return (largest > 0.0) - (largest < 0.0);
  }

 private:
  std::array<double, N> c_{};
  std::size_t size_ = 0;
};

// Adds sign * a * b exactly (two components).
template <std::size_t N>
inline void add_product(Expansion<N>& sum, double sign, double a, double b) {
  double p, e;
  two_product(a, b, p, e);
  sum.add(sign * p);  // negation is exact
  sum.add(sign * e);
}

// Adds sign * a * b * c exactly: a*b = p + e exactly, then p*c and e*c are each split again,
// giving four doubles whose sum is the exact triple product.
template <std::size_t N>
inline void add_product(Expansion<N>& sum, double sign, double a, double b, double c) {
  double p, e;
  two_product(a, b, p, e);
  double p1, e1, p2, e2;
  two_product(p, c, p1, e1);
  two_product(e, c, p2, e2);
  sum.add(sign * p1);
  sum.add(sign * e1);
  sum.add(sign * p2);
  sum.add(sign * e2);
}

// Adds sign * det[p; q; r] (rows are points) exactly: its six triple products.
template <std::size_t N>
inline void add_det3(Expansion<N>& sum, double sign, const Vec3& p, const Vec3& q, const Vec3& r) {
  add_product(sum, sign, p.x, q.y, r.z);
  add_product(sum, -sign, p.x, q.z, r.y);
  add_product(sum, -sign, p.y, q.x, r.z);
  add_product(sum, sign, p.y, q.z, r.x);
  add_product(sum, sign, p.z, q.x, r.y);
  add_product(sum, -sign, p.z, q.y, r.x);
}

}  // namespace detail

// ---------------------------------------------------------------------------------------------
// orient2d
// ---------------------------------------------------------------------------------------------

// +1 if (a, b, c) turn counterclockwise in the (u, v) plane, -1 if clockwise, 0 if collinear:
// the sign of det[[au, av, 1], [bu, bv, 1], [cu, cv, 1]], computed exactly (no filter). Public so
// the tests can compare it with the filtered form.
inline int orient2d_exact(double au, double av, double bu, double bv, double cu, double cv) {
  // Expanded along the column of ones: au*bv - au*cv - av*bu + av*cu + bu*cv - bv*cu.
  detail::Expansion<16> sum;
  detail::add_product(sum, 1.0, au, bv);
  detail::add_product(sum, -1.0, au, cv);
  detail::add_product(sum, -1.0, av, bu);
  detail::add_product(sum, 1.0, av, cu);
  detail::add_product(sum, 1.0, bu, cv);
  detail::add_product(sum, -1.0, bv, cu);
  return sum.sign();
}

// Same sign, filtered: Shewchuk's orient2d stage A, then the exact expansion when the filter
// cannot certify the sign.
inline int orient2d(double au, double av, double bu, double bv, double cu, double cv) {
  const double left = (au - cu) * (bv - cv);
  const double right = (av - cv) * (bu - cu);
  const double det = left - right;
  // When the two products have opposite signs (or one is zero) no cancellation is possible:
  // rounding preserves signs and zeros, so the computed sign is exact.
  double magnitude;
  if (left > 0.0) {
    if (right <= 0.0) return (det > 0.0) - (det < 0.0);
    magnitude = left + right;
  } else if (left < 0.0) {
    if (right >= 0.0) return (det > 0.0) - (det < 0.0);
    magnitude = -left - right;
  } else {
    return (det > 0.0) - (det < 0.0);
  }
  const double bound = detail::kOrient2dBound * magnitude;
  if (det > bound) return 1;
  if (-det > bound) return -1;
  return orient2d_exact(au, av, bu, bv, cu, cv);
}

// ---------------------------------------------------------------------------------------------
// orient3d
// ---------------------------------------------------------------------------------------------

// Sign of the triple product (b - a) . ((c - a) x (d - a)) = ((b - a) x (c - a)) . (d - a):
// +1 if d lies on the side of plane (a, b, c) that the normal of the counterclockwise triangle
// a -> b -> c points to (for an outward-oriented mesh face: outside), -1 on the other side, 0 if
// the four points are coplanar.
//
// orient3d_raw_products: the triple product equals -det of the 4x4 matrix with rows (p, 1);
// expanding that along its column of ones gives det3(b,c,d) - det3(a,c,d) + det3(a,b,d) -
// det3(a,b,c), 24 products of raw coordinates, all exact. Always applicable, but its 96-term sum
// costs a few microseconds.
inline int orient3d_raw_products(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  detail::Expansion<100> sum;  // 24 products x 4 components = 96 doubles at most
  detail::add_det3(sum, 1.0, b, c, d);
  detail::add_det3(sum, -1.0, a, c, d);
  detail::add_det3(sum, 1.0, a, b, d);
  detail::add_det3(sum, -1.0, a, b, c);
  return sum.sign();
}

// Exact, no filter. Why two paths: the inputs that reach the exact stage are nearly coplanar
// points, which in a pack are nearby points (a contact), and the differences of nearby doubles
// are usually computed without rounding (Sterbenz). When TwoSum proves all nine differences to d
// exact, the 3x3 determinant of the differences IS the exact triple product (up to sign) and
// needs only 6 products (24 components); otherwise the raw-product expansion is used. Public so
// the tests can compare both with the filtered form.
inline int orient3d_exact(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  const Vec3* const rows[3] = {&a, &b, &c};
  Vec3 diff[3];
  for (int i = 0; i < 3; ++i) {
    double tail_x, tail_y, tail_z;
    detail::two_sum(rows[i]->x, -d.x, diff[i].x, tail_x);
    detail::two_sum(rows[i]->y, -d.y, diff[i].y, tail_y);
    detail::two_sum(rows[i]->z, -d.z, diff[i].z, tail_z);
    if (tail_x != 0.0 || tail_y != 0.0 || tail_z != 0.0) return orient3d_raw_products(a, b, c, d);
  }
  // (b - a) . ((c - a) x (d - a)) = -det[a - d; b - d; c - d].
  detail::Expansion<28> sum;
  detail::add_det3(sum, -1.0, diff[0], diff[1], diff[2]);
  return sum.sign();
}

// Same sign, filtered: Shewchuk's orient3d stage A (determinant of the differences to d, with
// the proven bound on its rounding error), then the exact expansion.
inline int orient3d(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  const double adx = a.x - d.x, bdx = b.x - d.x, cdx = c.x - d.x;
  const double ady = a.y - d.y, bdy = b.y - d.y, cdy = c.y - d.y;
  const double adz = a.z - d.z, bdz = b.z - d.z, cdz = c.z - d.z;

  const double bdxcdy = bdx * cdy, cdxbdy = cdx * bdy;
  const double cdxady = cdx * ady, adxcdy = adx * cdy;
  const double adxbdy = adx * bdy, bdxady = bdx * ady;

  // Shewchuk's det[a - d; b - d; c - d], which is minus our triple product.
  const double det = adz * (bdxcdy - cdxbdy) + bdz * (cdxady - adxcdy) + cdz * (adxbdy - bdxady);
  const double permanent = (std::fabs(bdxcdy) + std::fabs(cdxbdy)) * std::fabs(adz) +
                           (std::fabs(cdxady) + std::fabs(adxcdy)) * std::fabs(bdz) +
                           (std::fabs(adxbdy) + std::fabs(bdxady)) * std::fabs(cdz);
  const double bound = detail::kOrient3dBound * permanent;
  if (det > bound) return -1;
  if (-det > bound) return 1;
  return orient3d_exact(a, b, c, d);
}

}  // namespace s3d::ref::exact

// atan2 for the rotation sweep's angular pruning: a polynomial with a stated error bound instead
// of libm's correctly rounded atan2, which cost ~5 % of a rotation run (one call per vertex taken
// into a sweep's frame). Branch-free, so loops over vertices vectorise.
//
// Only for bounds: every arc built from these angles is widened by kAtan2ApproxError on each
// side (angular_arc.h), so it holds the arc the exact angles span and pruning stays conservative;
// the contact angles themselves come from the kernels, which use std::atan2.
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>

namespace s3d::kern {

// |atan2_approx(y, x) - std::atan2(y, x)| <= this, for finite y, x. The polynomial's error on
// [0, 1] is 5.8e-9 (measured on a grid of 2e6 points, docs/kernels.md); the octant reduction
// adds a few ulps of pi. The bound leaves a factor of 17.
inline constexpr double kAtan2ApproxError = 1e-7;

inline double atan2_approx(double y, double x) {
  // atan(t) ~ t P(t^2) on [0, 1], fitted by reweighted least squares (degree 8 in t^2).
  constexpr double c0 = 0.9999998863622258, c1 = -0.3333259692471203, c2 = 0.1998590527406055,
                   c3 = -0.14161219572005745, c4 = 0.10498913291691347, c5 = -0.07234794166821273,
                   c6 = 0.039780531156269186, c7 = -0.014400956080350386, c8 = 0.0024566286905437495;
  const double ax = std::fabs(x), ay = std::fabs(y);
  const double hi = std::max(ax, ay), lo = std::min(ax, ay);
  const double t = hi > 0.0 ? lo / hi : 0.0;
  const double s = t * t;
  double p = c8;
  p = p * s + c7;
  p = p * s + c6;
  p = p * s + c5;
  p = p * s + c4;
  p = p * s + c3;
  p = p * s + c2;
  p = p * s + c1;
  p = p * s + c0;
  double a = p * t;                                     // in [0, pi/4]: the angle to the nearer axis
  a = ay > ax ? 0.5 * std::numbers::pi - a : a;         // first quadrant
  a = std::signbit(x) ? std::numbers::pi - a : a;       // upper half plane (-0.0 counts as left, as in std::atan2)
  return std::copysign(a, y);                           // as std::atan2, -0.0 gives the lower half
}

}  // namespace s3d::kern

// Tests for kern::atan2_approx (kernels/fast_atan2.h), the rotation sweep's angles for pruning.
//
// Why: the sweep discards feature pairs whose angular arcs cannot meet before the best contact.
// Arcs are built from these angles and widened by kAtan2ApproxError; if the stated bound were
// wrong anywhere, a pair that meets could be discarded and a grain would turn into another.
// So: the bound on a dense grid of directions in every octant and at many scales, the special
// inputs std::atan2 defines (zeros, signed zeros, axes), and widened arcs holding the exact ones.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "engine/settle/angular_arc.h"
#include "kernels/fast_atan2.h"

namespace {

using s3d::kern::atan2_approx;
using s3d::kern::kAtan2ApproxError;

// The difference of two angles as a turn, so that pi and -pi count as equal.
double angle_error(double a, double b) {
  double d = std::fabs(a - b);
  return std::min(d, 2.0 * std::numbers::pi - d);
}

TEST(FastAtan2, WithinItsBoundOnEveryDirectionAndScale) {
  double worst = 0.0;
  const int n = 400000;
  for (double scale : {1e-300, 1e-12, 1e-3, 1.0, 7.5, 1e6, 1e300}) {
    for (int i = 0; i < n; ++i) {
      const double phi = -std::numbers::pi + 2.0 * std::numbers::pi * (i + 0.5) / n;
      const double x = scale * std::cos(phi), y = scale * std::sin(phi);
      const double e = angle_error(atan2_approx(y, x), std::atan2(y, x));
      ASSERT_LE(e, kAtan2ApproxError) << "x " << x << " y " << y;
      worst = std::max(worst, e);
    }
  }
  // The polynomial is good to 5.8e-9; much more means a wrong coefficient even inside the bound.
  EXPECT_LT(worst, 1e-8);
}

TEST(FastAtan2, RandomPointsAndNearDiagonals) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> ex(-40, 40);
  for (int i = 0; i < 1000000; ++i) {
    double x = std::ldexp(u(rng), ex(rng)), y = std::ldexp(u(rng), ex(rng));
    if (i % 4 == 0) y = std::copysign(std::fabs(x) * (1.0 + 1e-12 * u(rng)), y);  // |y| ~ |x|: octant switch
    ASSERT_LE(angle_error(atan2_approx(y, x), std::atan2(y, x)), kAtan2ApproxError) << x << " " << y;
  }
}

TEST(FastAtan2, SpecialInputsAsStdAtan2) {
  const double pi = std::numbers::pi;
  for (double x : {1.0, -1.0, 1e-310, -1e-310, 0.0, -0.0})
    for (double y : {1.0, -1.0, 1e-310, -1e-310, 0.0, -0.0}) {
      const double got = atan2_approx(y, x), want = std::atan2(y, x);
      EXPECT_FALSE(std::isnan(got));
      // Same half plane (the sign of zero picks it, as for std::atan2), within the bound.
      EXPECT_LE(std::fabs(got - want), kAtan2ApproxError) << "x " << x << " y " << y;
    }
  EXPECT_EQ(atan2_approx(0.0, 0.0), 0.0);
  EXPECT_NEAR(atan2_approx(0.0, -1.0), pi, kAtan2ApproxError);
  EXPECT_NEAR(atan2_approx(-0.0, -1.0), -pi, kAtan2ApproxError);
  EXPECT_NEAR(atan2_approx(1.0, 0.0), pi / 2, kAtan2ApproxError);
  EXPECT_NEAR(atan2_approx(-1.0, 0.0), -pi / 2, kAtan2ApproxError);
  EXPECT_LE(std::fabs(atan2_approx(1.0, 1.0) - pi / 4), kAtan2ApproxError);
}

// What the sweep relies on: an arc built from approximate angles and widened by the bound holds
// every exact angle of the feature.
TEST(FastAtan2, WidenedArcsHoldTheExactAngles) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int tested = 0;
  for (int i = 0; i < 200000; ++i) {
    double x[3], y[3], exact[3], approx[3];
    const double cx = 2.0 * u(rng), cy = 2.0 * u(rng), r = 0.3 * std::fabs(u(rng)) + 1e-9;
    for (int k = 0; k < 3; ++k) {
      x[k] = cx + r * u(rng);
      y[k] = cy + r * u(rng);
      exact[k] = std::atan2(y[k], x[k]);
      approx[k] = atan2_approx(y[k], x[k]);
    }
    const s3d::AngularArc arc = s3d::arc_of(approx, 3, kAtan2ApproxError);
    if (arc.full) continue;
    ++tested;
    for (int k = 0; k < 3; ++k)
      ASSERT_LE(s3d::forward_angle(arc.lo, exact[k]), arc.span) << "case " << i << " corner " << k;
    const s3d::AngularArc point = s3d::point_arc(approx[0], kAtan2ApproxError);
    ASSERT_LE(s3d::forward_angle(point.lo, exact[0]), point.span);
  }
  EXPECT_GT(tested, 100000);
}

}  // namespace

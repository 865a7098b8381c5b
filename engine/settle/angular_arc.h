// Angular extent of a feature about the z axis of the rotation frame, and the earliest turning
// angle at which a moving arc can reach a fixed one. The rotation sweep skips feature pairs that
// cannot meet before the best contact found so far, before paying for the closed forms' trig.
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>

namespace s3d {

struct AngularArc {
  double lo = 0.0;    // radians
  double span = 0.0;  // the arc is [lo, lo + span]
  bool full = true;   // the feature surrounds the axis (or comes too close to it to tell)
};

// Angle from `from` forward to `to`, in [0, 2 pi). Inputs are within a turn or two of each other
// (angles from atan2 and arc ends near them), so a few conditional adds replace fmod.
inline double forward_angle(double from, double to) {
  constexpr double two_pi = 2.0 * std::numbers::pi;
  double d = to - from;
  while (d < 0.0) d += two_pi;
  while (d >= two_pi) d -= two_pi;
  return d;
}

// Wrapped into [-pi, pi] for inputs within a couple of turns of 0.
inline double centred_angle(double d) {
  constexpr double pi = std::numbers::pi, two_pi = 2.0 * std::numbers::pi;
  while (d > pi) d -= two_pi;
  while (d < -pi) d += two_pi;
  return d;
}

// Arc spanned by n angles of a feature that does not surround the axis (span < pi). Angles known
// to within `error` (kern::atan2_approx) give the arc widened by that on each side, which holds
// the arc of the exact angles.
inline AngularArc arc_of(const double* phi, int n, double error = 0.0) {
  AngularArc a;
  double lo = 0.0, hi = 0.0;
  for (int i = 1; i < n; ++i) {
    const double d = centred_angle(phi[i] - phi[0]);
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  a.lo = phi[0] + lo - error;
  a.span = hi - lo + 2.0 * error;
  a.full = !(a.span < std::numbers::pi);
  return a;
}

inline AngularArc point_arc(double phi, double error = 0.0) { return {phi - error, 2.0 * error, false}; }

}  // namespace s3d

// Closest points between features, for finding what a grain touches in its current pose.
//
// The pathway recomputes its contacts from the geometry after every move (rather than carrying
// them along as bookkeeping): a contact is a pair of features closer than the contact tolerance.
// Region-based closest-point routines (Ericson, Real-Time Collision Detection, 5.1.5 and 5.1.9),
// with the degenerate cases (zero-length segments, parallel segments, slivers) handled so that
// they return a correct closest pair, never NaN.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "kernels/tolerances.h"
#include "kernels/vec3.h"

namespace s3d::kern {

struct ClosestPoint {
  Vec3 point{};          // on the triangle
  double dist2 = 0.0;    // squared distance
  double u = 0.0, v = 0.0;  // barycentric: point = a + u (b - a) + v (c - a)
};

inline ClosestPoint closest_point_triangle(Vec3 p, Vec3 a, Vec3 b, Vec3 c) {
  ClosestPoint r;
  auto done = [&](double u, double v) {
    r.u = u;
    r.v = v;
    r.point = a + u * (b - a) + v * (c - a);
    r.dist2 = norm2(p - r.point);
    return r;
  };
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0.0 && d2 <= 0.0) return done(0.0, 0.0);  // vertex a
  const Vec3 bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0.0 && d4 <= d3) return done(1.0, 0.0);  // vertex b
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {  // edge ab
    const double den = d1 - d3;
    return done(den > 0.0 ? d1 / den : 0.0, 0.0);
  }
  const Vec3 cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0.0 && d5 <= d6) return done(0.0, 1.0);  // vertex c
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {  // edge ac
    const double den = d2 - d6;
    return done(0.0, den > 0.0 ? d2 / den : 0.0);
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {  // edge bc
    const double den = (d4 - d3) + (d5 - d6);
    const double w = den > 0.0 ? (d4 - d3) / den : 0.0;
    return done(1.0 - w, w);
  }
  const double den = va + vb + vc;
  if (!(den > 0.0)) {
    // Sliver: no interior; the closest point lies on one of its edges.
    ClosestPoint best;
    best.dist2 = std::numeric_limits<double>::infinity();
    const Vec3 corners[3] = {a, b, c};
    for (int k = 0; k < 3; ++k) {
      const Vec3 e0 = corners[k], e1 = corners[(k + 1) % 3], e = e1 - e0;
      const double ee = norm2(e);
      const double t = ee > 0.0 ? std::clamp(dot(p - e0, e) / ee, 0.0, 1.0) : 0.0;
      const Vec3 q = e0 + t * e;
      const double d = norm2(p - q);
      if (d < best.dist2) {
        best.dist2 = d;
        best.point = q;
      }
    }
    return best;
  }
  return done(vb / den, vc / den);  // interior
}

// Closest point of segment a-b to p (a point segment: a).
inline Vec3 closest_point_segment(Vec3 p, Vec3 a, Vec3 b) {
  const Vec3 ab = b - a;
  const double l2 = norm2(ab);
  if (!(l2 > 0.0)) return a;
  return a + std::clamp(dot(p - a, ab) / l2, 0.0, 1.0) * ab;
}

struct ClosestSegments {
  Vec3 on_first{}, on_second{};
  double s = 0.0, t = 0.0;
  double dist2 = 0.0;
};

inline ClosestSegments closest_points_segments(Vec3 p0, Vec3 p1, Vec3 q0, Vec3 q1) {
  ClosestSegments r;
  const Vec3 d1 = p1 - p0, d2 = q1 - q0, w = p0 - q0;
  const double a = norm2(d1), e = norm2(d2), f = dot(d2, w);
  double s = 0.0, t = 0.0;
  if (!(a > 0.0) && !(e > 0.0)) {
    s = t = 0.0;
  } else if (!(a > 0.0)) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = dot(d1, w);
    if (!(e > 0.0)) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = dot(d1, d2);
      const double den = a * e - b * b;  // >= 0; ~0 for parallel segments
      // Parallel (den tiny relative to a e): any s works; take s = 0 and let the clamping below
      // find the matching t, then refine s for that t.
      s = den > kSegmentParallelRel * a * e ? std::clamp((b * f - c * e) / den, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1.0) {
        t = 1.0;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  r.s = s;
  r.t = t;
  r.on_first = p0 + s * d1;
  r.on_second = q0 + t * d2;
  r.dist2 = norm2(r.on_first - r.on_second);
  return r;
}

}  // namespace s3d::kern

// Contacts under rotation about the z axis (paper Appendix A.3-A.4, section 10), re-derived.
//
// Frame: after the change of basis of eq. 7/8 the pivot is the origin and the rotation axis is z.
// A moving point p turns to R(sense * theta) p, theta >= 0, where R is the right-handed rotation
// about +z (x towards y) and sense is +1 or -1. Each kernel returns the smallest theta in
// [0, max_angle] at which a moving feature first meets a fixed one while moving INTO it (the
// shadow rule of section 10: a feature that turns away from a surface, or only grazes it, cannot
// hit it), or kNoAngle.
//
// Why not the appendix's formulas verbatim (docs/kernels.md):
//  - A.27 divides by n20z, which is zero for every triangle with an edge parallel to the xy plane;
//    here the plane is intersected with the point's circle directly: with the plane N . x = c and
//    the circle p(psi) = (rho cos psi, rho sin psi, pz), rho |N_xy| cos(psi - beta) = c - Nz pz,
//    which has no division by a triangle edge and only degenerates when the circle lies in a
//    plane z = const (then the edges' kernels find the contact).
//  - A.63 should read (m0x + s m10x)^2 + (m0y + s m10y)^2 on the right (the appendix writes m_x,
//    m_y), and the linear coefficient of A.64 is X1 X2 + Y1 Y2 - (m0x m10x + m0y m10y) n10z^2 (the
//    appendix has a minus inside the bracket). A.52 also divides by n10z; here the z constraint
//    is solved for whichever of s and t has the larger coefficient, and the case of two edges in
//    one plane z = const is solved as circle-segment intersections.
//  - Lines at equal distance from the axis (the quadratic vanishes identically: every point of
//    the overlap meets its partner at some angle) have their first contact at an end of the
//    overlap, because the meeting angle is monotonic along it; the ends are evaluated directly.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "kernels/tolerances.h"
#include "kernels/vec3.h"

namespace s3d::kern {

inline constexpr double kNoAngle = std::numeric_limits<double>::infinity();

struct RotationHit {
  double angle = kNoAngle;  // theta in [0, max_angle], or kNoAngle
  Vec3 point{};             // contact point in the frame (on the fixed feature)
  double s = 0.0, t = 0.0;  // parameters on the features (barycentric for a triangle)
};

namespace detail {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// theta = sense * (to - from), wrapped into [0, 2 pi); values a rounding error below 0 (a contact
// that exists now) become 0 instead of 2 pi.
inline double sweep_angle(double from, double to, double sense) {
  // from and to come from atan2 (in [-pi, pi]), so one wrap brings the difference to [-pi, pi].
  double a = sense * (to - from);
  if (a > std::numbers::pi) a -= kTwoPi;
  else if (a < -std::numbers::pi) a += kTwoPi;
  if (a < 0.0) a = a < -kAngleSlack ? a + kTwoPi : 0.0;
  return a;
}

inline Vec3 rotate_z(Vec3 p, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {c * p.x - s * p.y, s * p.x + c * p.y, p.z};
}

// Velocity direction of a point at x turning about +z in `sense`: sense * (z x x).
inline Vec3 sweep_velocity(Vec3 x, double sense) { return {-sense * x.y, sense * x.x, 0.0}; }

// Moving into the surface with outward normal n: v . n clearly negative. Grazing (v . n within
// kApproachSine of 0) does not count: such a contact cannot lead to interpenetration.
inline bool approaches(Vec3 v, Vec3 n) {
  const double vn = dot(v, n);
  return vn < -kApproachSine * std::sqrt(norm2(v) * norm2(n));
}

// Angles psi in (-pi, pi] on the circle of radius rho at height pz where N . x = c, i.e.
// A cos psi + B sin psi = C with A = rho Nx, B = rho Ny, C = c - Nz pz. Returns how many (0-2).
inline int circle_plane_angles(double rho, double pz, Vec3 n, double c, double psi[2]) {
  const double a = rho * n.x, b = rho * n.y, rhs = c - n.z * pz;
  const double r = std::sqrt(a * a + b * b);
  // The circle lies (almost) in a plane z = const parallel to the surface, or on the axis: no
  // isolated crossing (the circle is in the plane or misses it); edges find such contacts.
  if (!(r > kParallelSine * rho * norm(n))) return 0;
  const double k = rhs / r;
  if (k > 1.0 + kParamSlack || k < -1.0 - kParamSlack) return 0;
  const double beta = std::atan2(b, a);
  const double alpha = std::acos(std::clamp(k, -1.0, 1.0));
  psi[0] = beta - alpha;
  psi[1] = beta + alpha;
  return alpha > 0.0 ? 2 : 1;
}

}  // namespace detail

// Point p (moving) against the plane N . x = c, entered from the side N points to. For the floor
// and the side walls. N need not be unit.
inline RotationHit rotation_point_plane(Vec3 p, Vec3 n, double c, double sense, double max_angle) {
  RotationHit best;
  const double rho = radius_xy(p);
  double psi[2];
  const int count = detail::circle_plane_angles(rho, p.z, n, c, psi);
  const double phi = std::atan2(p.y, p.x);
  for (int i = 0; i < count; ++i) {
    const double theta = detail::sweep_angle(phi, psi[i], sense);
    if (theta > max_angle || theta >= best.angle) continue;
    const Vec3 q{rho * std::cos(psi[i]), rho * std::sin(psi[i]), p.z};
    if (!detail::approaches(detail::sweep_velocity(q, sense), n)) continue;
    best.angle = theta;
    best.point = q;
  }
  return best;
}

// Point p (moving) against the triangle n0 n1 n2 (fixed, counter-clockwise seen from outside).
// For a fixed point against a moving triangle, call with the roles swapped and -sense: relative
// to the triangle the point turns the other way.
inline RotationHit rotation_point_triangle(Vec3 p, Vec3 n0, Vec3 n1, Vec3 n2, double sense,
                                           double max_angle) {
  RotationHit best;
  const Vec3 e1 = n1 - n0, e2 = n2 - n0;
  const Vec3 n = cross(e1, e2);  // outward, |n| = twice the area
  const double nn = norm2(n);
  if (!(nn > 0.0)) return best;
  const double rho = radius_xy(p);
  double psi[2];
  const int count = detail::circle_plane_angles(rho, p.z, n, dot(n, n0), psi);
  const double phi = std::atan2(p.y, p.x);
  for (int i = 0; i < count; ++i) {
    const double theta = detail::sweep_angle(phi, psi[i], sense);
    if (theta > max_angle || theta >= best.angle) continue;
    const Vec3 q{rho * std::cos(psi[i]), rho * std::sin(psi[i]), p.z};
    // Barycentric coordinates of q in the triangle's plane (A.42/A.43 in vector form).
    const Vec3 d = q - n0;
    const double u = dot(cross(d, e2), n) / nn;
    const double v = dot(cross(e1, d), n) / nn;
    if (u < -kParamSlack || v < -kParamSlack || u + v > 1.0 + kParamSlack) continue;
    if (!detail::approaches(detail::sweep_velocity(q, sense), n)) continue;
    best.angle = theta;
    best.point = q;
    best.s = u;
    best.t = v;
  }
  return best;
}

// Segment m0-m1 (moving) against segment n0-n1 (fixed). bn points out of the fixed solid at its
// edge (e.g. the sum of the two adjacent faces' outward normals): it orients the contact normal
// for the shadow rule. At a true first contact between convex edges the normal across both edges
// lies in the fixed edge's normal cone, so its sign is the one with a positive dot product with bn.
// One closed form (the corrected A.63-A.65 quadratic with its planar, parallel and tangent cases)
// kept in one piece, so that the batched twin (rotation_batch.h) reads against it case by case.
inline RotationHit rotation_edge_edge(Vec3 m0, Vec3 m1, Vec3 n0, Vec3 n1, Vec3 bn, double sense,
                                      double max_angle) {
  RotationHit best;
  const Vec3 m10 = m1 - m0, n10 = n1 - n0;
  const double lm = norm(m10), ln = norm(n10);
  if (!(lm > 0.0) || !(ln > 0.0)) return best;
  const double scale = std::max({norm(m0), norm(m1), norm(n0), norm(n1)});
  const double len_tol = kParallelSine * scale;

  // A candidate contact: moving point at parameter s meets fixed point at t. Checks the meeting
  // (same radius), computes the angle and applies the shadow rule. `planar`: both edges lie in a
  // plane z = const; then the normal across both edges is z, perpendicular to every velocity,
  // and the contact's normal lies in the plane instead: across the fixed edge where an end of
  // the moving edge touches it, across the moving edge where it touches an end of the fixed one.
  enum class Planar { no, moving_end, fixed_end };
  auto consider = [&](double s, double t, Planar planar = Planar::no) {
    if (!(s >= -kParamSlack && s <= 1.0 + kParamSlack && t >= -kParamSlack && t <= 1.0 + kParamSlack))
      return;  // also rejects NaN
    s = std::clamp(s, 0.0, 1.0);
    t = std::clamp(t, 0.0, 1.0);
    const Vec3 m = m0 + s * m10, c = n0 + t * n10;
    const double rm = radius_xy(m), rc = radius_xy(c);
    if (!(rm > len_tol)) return;  // on the axis: it does not move (the pivot itself)
    if (std::fabs(rm - rc) > kMeetingSlackFactor * len_tol || std::fabs(m.z - c.z) > kMeetingSlackFactor * len_tol)
      return;
    const double theta = detail::sweep_angle(std::atan2(m.y, m.x), std::atan2(c.y, c.x), sense);
    if (theta > max_angle || theta >= best.angle) return;
    // Contact normal: across both edges (moving edge in its pose at theta), pointing out of the
    // fixed solid. For parallel edges, the fixed edge's outward direction across the edge.
    const Vec3 em = detail::rotate_z(m10, sense * theta);
    Vec3 d;
    if (planar == Planar::moving_end) d = cross(Vec3{0, 0, 1}, n10);
    else if (planar == Planar::fixed_end) d = cross(Vec3{0, 0, 1}, em);
    else d = cross(em, n10);
    if (!(norm(d) > kParallelSine * lm * ln)) d = bn - (dot(bn, n10) / (ln * ln)) * n10;
    if (dot(d, bn) < 0.0) d = -d;
    // Without an outward direction to go by, keep the contact: stopping early leaves a gap,
    // missing a contact would let the grains interpenetrate.
    if (norm2(d) > 0.0 && !detail::approaches(detail::sweep_velocity(c, sense), d)) return;
    best.angle = theta;
    best.point = c;
    best.s = s;
    best.t = t;
  };

  const bool m_flat = std::fabs(m10.z) <= kParallelSine * lm;
  const bool n_flat = std::fabs(n10.z) <= kParallelSine * ln;
  if (m_flat && n_flat) {
    // Both edges in planes z = const: they meet only in the same plane, and then an end of one
    // touches the other (circle-segment intersections in that plane).
    if (std::fabs(m0.z - n0.z) > len_tol) return best;
    auto solve = [](Vec3 a0, Vec3 a10, double r2, double out[2]) {
      // |a0 + u a10|^2 = r2 in the xy plane.
      const double qa = a10.x * a10.x + a10.y * a10.y, qb = a0.x * a10.x + a0.y * a10.y,
                   qc = a0.x * a0.x + a0.y * a0.y - r2;
      if (!(qa > 0.0)) return 0;
      double disc = qb * qb - qa * qc;
      if (disc < 0.0) {
        if (disc < -kParamSlack * (qb * qb + std::fabs(qa * qc))) return 0;
        disc = 0.0;
      }
      const double root = std::sqrt(disc);
      out[0] = (-qb - root) / qa;
      out[1] = (-qb + root) / qa;
      return 2;
    };
    double u[2];
    for (double s_end : {0.0, 1.0}) {  // an end of the moving edge meets the fixed edge
      const Vec3 e = m0 + s_end * m10;
      for (int i = 0, k = solve(n0, n10, e.x * e.x + e.y * e.y, u); i < k; ++i)
        consider(s_end, u[i], Planar::moving_end);
    }
    for (double t_end : {0.0, 1.0}) {  // an end of the fixed edge is met by the moving edge
      const Vec3 f = n0 + t_end * n10;
      for (int i = 0, k = solve(m0, m10, f.x * f.x + f.y * f.y, u); i < k; ++i)
        consider(u[i], t_end, Planar::fixed_end);
    }
    return best;
  }

  // z constraint m0z + s m10z = n0z + t n10z, solved for the parameter with the larger
  // coefficient: s = s0 + s1 u, t = t0 + t1 u with free parameter u (u = t or u = s).
  double s0, s1, t0, t1;
  if (std::fabs(m10.z) >= std::fabs(n10.z)) {
    s0 = (n0.z - m0.z) / m10.z;
    s1 = n10.z / m10.z;
    t0 = 0.0;
    t1 = 1.0;
  } else {
    t0 = (m0.z - n0.z) / n10.z;
    t1 = m10.z / n10.z;
    s0 = 0.0;
    s1 = 1.0;
  }
  // In xy: m(s(u)) = P + u Q and n(t(u)) = R + u S; equal radii: |P + uQ|^2 = |R + uS|^2, i.e.
  // A u^2 + 2 B u + C = 0 (the corrected A.63-A.65).
  const double px = m0.x + s0 * m10.x, py = m0.y + s0 * m10.y, qx = s1 * m10.x, qy = s1 * m10.y;
  const double rx = n0.x + t0 * n10.x, ry = n0.y + t0 * n10.y, sx = t1 * n10.x, sy = t1 * n10.y;
  const double qa = (qx * qx + qy * qy) - (sx * sx + sy * sy);
  const double qb = (px * qx + py * qy) - (rx * sx + ry * sy);
  const double qc = (px * px + py * py) - (rx * rx + ry * ry);
  const double mag = scale * scale;  // size of the terms, for the vanishing tests
  auto at = [&](double u) { consider(s0 + s1 * u, t0 + t1 * u); };
  // A root of the expanded quadratic loses digits when P and R lie far from the axis and the
  // meeting point close to it (B^2 - AC cancels). Newton steps on the unexpanded difference of
  // squared radii, f(u) = |P + uQ|^2 - |R + uS|^2, recover them: its terms are evaluated where
  // they are small. A step is kept only if it reduces |f|.
  auto polish = [&](double u) {
    for (int k = 0; k < 2; ++k) {
      const double mx = px + u * qx, my = py + u * qy, nx = rx + u * sx, ny = ry + u * sy;
      const double f = (mx * mx + my * my) - (nx * nx + ny * ny);
      const double df = 2.0 * ((qx * mx + qy * my) - (sx * nx + sy * ny));
      if (!(std::fabs(df) > 0.0)) break;
      const double v = u - f / df;
      const double vmx = px + v * qx, vmy = py + v * qy, vnx = rx + v * sx, vny = ry + v * sy;
      if (!(std::fabs((vmx * vmx + vmy * vmy) - (vnx * vnx + vny * vny)) < std::fabs(f))) break;
      u = v;
    }
    return u;
  };
  if (std::fabs(qa) <= kParamSlack * mag && std::fabs(qb) <= kParamSlack * mag &&
      std::fabs(qc) <= kParamSlack * mag) {
    // Equal distance from the axis all along (the infinite-contact case): the first contact is
    // at an end of the overlap, where s or t reaches 0 or 1.
    for (double end : {0.0, 1.0}) {
      if (s1 != 0.0) at((end - s0) / s1);
      if (t1 != 0.0) at((end - t0) / t1);
    }
    return best;
  }
  if (std::fabs(qa) <= kParamSlack * mag) {
    if (std::fabs(qb) > 0.0) at(polish(-qc / (2.0 * qb)));  // linear
    return best;
  }
  double disc = qb * qb - qa * qc;
  if (disc < 0.0) {
    // Tangency (B^2 - AC = 0) up to rounding: one double root; clearly negative: no meeting.
    if (disc < -kParamSlack * (qb * qb + std::fabs(qa * qc))) return best;
    disc = 0.0;
  }
  // Stable roots: q = -(B + sign(B) sqrt(disc)), u = q / A and u = C / q.
  const double q = -(qb + std::copysign(std::sqrt(disc), qb));
  at(polish(q / qa));
  if (q != 0.0) at(polish(qc / q));
  return best;
}

}  // namespace s3d::kern

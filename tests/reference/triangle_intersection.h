// Triangle-triangle references for the pack checker (tests/reference/pack_checker.h):
//  (a) triangles_intersect: do two closed triangles share at least one point? Decided with the
//      exact predicates of exact_predicates.h only, so touching configurations (vertex on face,
//      edge on edge, coplanar faces) get the mathematically right answer for the given doubles;
//  (b) triangle_distance: the Euclidean distance between two triangles and a closest point pair,
//      in plain double precision (a distance is a measurement compared with a tolerance, not a
//      sign, so rounding only costs a few ulps of the configuration size).
// Header-only, shares nothing with the engine.
//
// Structure of (a). Two closed triangles meet if and only if an edge of one meets the other
// (closed) triangle:
//  - not coplanar: the common points lie on the line where the planes cross; each triangle cuts
//    that line in a segment whose ends lie on its edges, and an end of the overlap of the two
//    segments is an end of one of them, i.e. a point of an edge of one triangle inside the other;
//  - coplanar: if neither boundary meets the other triangle, one triangle lies in the interior
//    of the other, and then its edges meet the other triangle.
// So the test is six exact segment-triangle tests (after a cheap exact rejection when one
// triangle lies strictly on one side of the other's plane). A segment that crosses the plane of
// a triangle meets it iff the three orientations of the segment's line against the triangle's
// edge lines (orient3d(p, q, a, b), ...) are not of strictly opposite signs (the Plücker-
// coordinate side test). Segments lying in the plane are decided in 2D after projecting along a
// coordinate axis that keeps the configuration non-degenerate; the axis is chosen by an exact
// orient2d, so the projection is a bijection of the plane and decides exactly as in 3D.
// Degenerate (collinear) triangles are accepted: such a "triangle" is the union of its edges and
// is tested as segments.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

#include "kernels/vec3.h"
#include "tests/reference/exact_predicates.h"

namespace s3d::ref {

using kern::Vec3;

struct Triangle {
  Vec3 a, b, c;
  const Vec3& operator[](int i) const { return i == 0 ? a : (i == 1 ? b : c); }
};

namespace tri_detail {

inline double coord(const Vec3& v, int axis) { return axis == 0 ? v.x : (axis == 1 ? v.y : v.z); }

// A point projected along a coordinate axis: the two remaining coordinates, in cyclic order
// (drop x -> (y, z), drop y -> (z, x), drop z -> (x, y)).
struct P2 {
  double u, v;
};
inline P2 project(const Vec3& p, int drop) {
  return {coord(p, (drop + 1) % 3), coord(p, (drop + 2) % 3)};
}
inline int orient2(const P2& a, const P2& b, const P2& c) {
  return exact::orient2d(a.u, a.v, b.u, b.v, c.u, c.v);
}

// Collinear in 3D iff the three projections onto the coordinate planes are all collinear (the
// projected signed areas are the components of (b - a) x (c - a)).
inline bool collinear3(const Vec3& a, const Vec3& b, const Vec3& c) {
  for (int k = 0; k < 3; ++k) {
    if (orient2(project(a, k), project(b, k), project(c, k)) != 0) return false;
  }
  return true;
}

// For points known to be coplanar: an axis to project along that is injective on their affine
// hull. If some triple spans the plane, any axis where that triple keeps a nonzero projected
// area works (the plane is then not parallel to the axis). If the points are collinear, any axis
// where two of them project apart works (the line is not parallel to it). If they all coincide,
// anything works.
template <std::size_t N>
inline int projection_axis(const std::array<Vec3, N>& pts) {
  for (std::size_t i = 0; i < N; ++i) {
    for (std::size_t j = i + 1; j < N; ++j) {
      for (std::size_t l = j + 1; l < N; ++l) {
        for (int k = 0; k < 3; ++k) {
          if (orient2(project(pts[i], k), project(pts[j], k), project(pts[l], k)) != 0) return k;
        }
      }
    }
  }
  for (std::size_t i = 0; i < N; ++i) {
    for (std::size_t j = i + 1; j < N; ++j) {
      for (int k = 0; k < 3; ++k) {
        const P2 pi = project(pts[i], k), pj = project(pts[j], k);
        if (pi.u != pj.u || pi.v != pj.v) return k;
      }
    }
  }
  return 2;
}

// r, known to be collinear with p and q, lies on the closed segment [p, q] (coordinate-wise
// betweenness; exact, as it only compares).
inline bool between(const P2& p, const P2& q, const P2& r) {
  return std::min(p.u, q.u) <= r.u && r.u <= std::max(p.u, q.u) && std::min(p.v, q.v) <= r.v &&
         r.v <= std::max(p.v, q.v);
}

// Closed 2D segments [p, q] and [r, s] share a point. Handles collinear overlap and segments
// reduced to a point.
inline bool segments_meet_2d(const P2& p, const P2& q, const P2& r, const P2& s) {
  const int o1 = orient2(p, q, r), o2 = orient2(p, q, s);
  const int o3 = orient2(r, s, p), o4 = orient2(r, s, q);
  if (o1 * o2 < 0 && o3 * o4 < 0) return true;  // proper crossing
  // Otherwise any common point is an endpoint of one segment lying on the other.
  return (o1 == 0 && between(p, q, r)) || (o2 == 0 && between(p, q, s)) ||
         (o3 == 0 && between(r, s, p)) || (o4 == 0 && between(r, s, q));
}

// x lies in the closed 2D triangle (a, b, c), which must not be degenerate.
inline bool point_in_triangle_2d(const P2& x, const P2& a, const P2& b, const P2& c) {
  const int o1 = orient2(a, b, x), o2 = orient2(b, c, x), o3 = orient2(c, a, x);
  const bool has_pos = o1 > 0 || o2 > 0 || o3 > 0;
  const bool has_neg = o1 < 0 || o2 < 0 || o3 < 0;
  return !(has_pos && has_neg);
}

// Closed 2D segment meets a closed non-degenerate 2D triangle: an endpoint is inside, or the
// segment crosses the boundary.
inline bool segment_meets_triangle_2d(const P2& p, const P2& q, const P2& a, const P2& b,
                                      const P2& c) {
  return point_in_triangle_2d(p, a, b, c) || point_in_triangle_2d(q, a, b, c) ||
         segments_meet_2d(p, q, a, b) || segments_meet_2d(p, q, b, c) ||
         segments_meet_2d(p, q, c, a);
}

// Closed 3D segments share a point. Non-coplanar segments lie on skew lines and cannot.
inline bool segments_meet_3d(const Vec3& p, const Vec3& q, const Vec3& r, const Vec3& s) {
  if (exact::orient3d(p, q, r, s) != 0) return false;
  const int k = projection_axis(std::array<Vec3, 4>{p, q, r, s});
  return segments_meet_2d(project(p, k), project(q, k), project(r, k), project(s, k));
}

// Closed segment [p, q] meets the closed triangle t. sp and sq are orient3d(t.a, t.b, t.c, p)
// and (.., q), passed in because the caller already has them; degenerate says t is collinear.
inline bool segment_meets_triangle(const Vec3& p, const Vec3& q, int sp, int sq, const Triangle& t,
                                   bool degenerate) {
  if (degenerate) {
    // A collinear triangle is the union of its three edges.
    return segments_meet_3d(p, q, t.a, t.b) || segments_meet_3d(p, q, t.b, t.c) ||
           segments_meet_3d(p, q, t.c, t.a);
  }
  if (sp * sq > 0) return false;  // strictly on one side of the plane
  if (sp == 0 && sq == 0) {
    // In the plane of t: decide in 2D along an axis that keeps t non-degenerate.
    const int k = projection_axis(std::array<Vec3, 3>{t.a, t.b, t.c});
    return segment_meets_triangle_2d(project(p, k), project(q, k), project(t.a, k), project(t.b, k),
                                     project(t.c, k));
  }
  // The segment crosses (or touches) the plane at exactly one point; that point is in t iff the
  // line pq does not pass strictly on different sides of two of t's edge lines.
  const int o1 = exact::orient3d(p, q, t.a, t.b);
  const int o2 = exact::orient3d(p, q, t.b, t.c);
  const int o3 = exact::orient3d(p, q, t.c, t.a);
  const bool has_pos = o1 > 0 || o2 > 0 || o3 > 0;
  const bool has_neg = o1 < 0 || o2 < 0 || o3 < 0;
  return !(has_pos && has_neg);
}

// Axis-aligned bounds of the closed triangles overlap (inclusive; exact, as it only compares).
inline bool bounds_overlap(const Triangle& s, const Triangle& t) {
  for (int k = 0; k < 3; ++k) {
    const double s_lo = std::min({coord(s.a, k), coord(s.b, k), coord(s.c, k)});
    const double s_hi = std::max({coord(s.a, k), coord(s.b, k), coord(s.c, k)});
    const double t_lo = std::min({coord(t.a, k), coord(t.b, k), coord(t.c, k)});
    const double t_hi = std::max({coord(t.a, k), coord(t.b, k), coord(t.c, k)});
    if (s_hi < t_lo || t_hi < s_lo) return false;
  }
  return true;
}

// Which edges of s meet t and which edges of t meet s; the one routine behind both the yes/no
// test and the approximate intersection point, so the two can never disagree.
struct EdgeHits {
  bool any = false;
  std::array<bool, 3> s_edges{};  // edge i of s is (s[i], s[(i + 1) % 3])
  std::array<bool, 3> t_edges{};
  std::array<int, 3> s_side{};  // orient3d of s's vertices against t's plane
  std::array<int, 3> t_side{};  // orient3d of t's vertices against s's plane
};

inline EdgeHits edge_hits(const Triangle& s, const Triangle& t, bool stop_at_first) {
  EdgeHits h;
  if (!bounds_overlap(s, t)) return h;
  for (int i = 0; i < 3; ++i) h.t_side[i] = exact::orient3d(s.a, s.b, s.c, t[i]);
  // t strictly on one side of s's plane: no common point. (A degenerate s has all sides 0 and is
  // never rejected here.)
  if (h.t_side[0] * h.t_side[1] > 0 && h.t_side[1] * h.t_side[2] > 0) return h;
  for (int i = 0; i < 3; ++i) h.s_side[i] = exact::orient3d(t.a, t.b, t.c, s[i]);
  if (h.s_side[0] * h.s_side[1] > 0 && h.s_side[1] * h.s_side[2] > 0) return h;

  const bool s_degenerate = collinear3(s.a, s.b, s.c);
  const bool t_degenerate = collinear3(t.a, t.b, t.c);
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    h.s_edges[i] = segment_meets_triangle(s[i], s[j], h.s_side[i], h.s_side[j], t, t_degenerate);
    h.any = h.any || h.s_edges[i];
    if (h.any && stop_at_first) return h;
  }
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    h.t_edges[i] = segment_meets_triangle(t[i], t[j], h.t_side[i], h.t_side[j], s, s_degenerate);
    h.any = h.any || h.t_edges[i];
    if (h.any && stop_at_first) return h;
  }
  return h;
}

// ---- double-precision closest points ------------------------------------------------------

inline double clamp01(double x) { return x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x); }

// Closest point to p on the segment [a, b] (a point if a == b).
inline Vec3 closest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double len2 = kern::dot(ab, ab);
  if (!(len2 > 0.0)) return a;
  return a + clamp01(kern::dot(p - a, ab) / len2) * ab;
}

}  // namespace tri_detail

// Closest point to p on the closed triangle t. Why candidates instead of the usual Voronoi-region
// walk: the region tests subtract nearly equal products for thin triangles and a misclassified
// region returns a wrong point. Here every candidate is a point of the triangle (the orthogonal
// projection is used only when it lies inside, by the sign of its sub-areas), so the result can
// only be off by rounding, never by a wrong decision. Degenerate triangles fall back to edges.
inline Vec3 closest_point_on_triangle(const Vec3& p, const Triangle& t) {
  Vec3 best = tri_detail::closest_on_segment(p, t.a, t.b);
  double best_d2 = kern::norm2(p - best);
  for (int i = 1; i < 3; ++i) {
    const Vec3 q = tri_detail::closest_on_segment(p, t[i], t[(i + 1) % 3]);
    const double d2 = kern::norm2(p - q);
    if (d2 < best_d2) best = q, best_d2 = d2;
  }
  const Vec3 n = kern::cross(t.b - t.a, t.c - t.a);
  const double nn = kern::dot(n, n);
  if (nn > 0.0) {
    const Vec3 q = p - (kern::dot(p - t.a, n) / nn) * n;
    const bool inside = kern::dot(kern::cross(t.b - t.a, q - t.a), n) >= 0.0 &&
                        kern::dot(kern::cross(t.c - t.b, q - t.b), n) >= 0.0 &&
                        kern::dot(kern::cross(t.a - t.c, q - t.c), n) >= 0.0;
    if (inside) {
      const double d2 = kern::norm2(p - q);
      if (d2 < best_d2) best = q;
    }
  }
  return best;
}

// Closest points of the closed segments [p1, q1] and [p2, q2] (Ericson, Real-Time Collision
// Detection 5.1.9, clamped parameters), followed by one more alternating refinement: each step
// minimises over one parameter with the other fixed, so it can only lower the distance, and it
// repairs the parameter that the near-parallel solve (tiny denominator) left imprecise. Exactly
// parallel segments take s = 0; the optimum over parallel segments is also attained at an
// endpoint, which the endpoint-to-triangle candidates of triangle_distance cover anyway.
inline void closest_points_segments(const Vec3& p1, const Vec3& q1, const Vec3& p2, const Vec3& q2,
                                    Vec3& c1, Vec3& c2) {
  using tri_detail::clamp01;
  const Vec3 d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = kern::dot(d1, d1), e = kern::dot(d2, d2), f = kern::dot(d2, r);
  double s = 0.0, t = 0.0;
  if (!(a > 0.0) && !(e > 0.0)) {
    s = t = 0.0;
  } else if (!(a > 0.0)) {
    t = clamp01(f / e);
  } else {
    const double c = kern::dot(d1, r);
    if (!(e > 0.0)) {
      s = clamp01(-c / a);
    } else {
      const double b = kern::dot(d1, d2);
      const double denom = a * e - b * b;
      s = denom > 0.0 ? clamp01((b * f - c * e) / denom) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = clamp01(-c / a);
      } else if (t > 1.0) {
        t = 1.0;
        s = clamp01((b - c) / a);
      }
      // Refinement: best s for this t, then best t for that s.
      s = clamp01((b * t - c) / a);
      t = clamp01((b * s + f) / e);
    }
  }
  c1 = p1 + s * d1;
  c2 = p2 + t * d2;
}

// Distance between two feature sets of two triangles: a vertex of one and the other triangle,
// or an edge of each. The minimum over all 15 is the triangle-triangle distance whenever the
// triangles do not intersect (the closest pair of two disjoint triangles always involves a
// vertex or two edges).
struct FeaturePair {
  double distance = 0.0;
  Vec3 p, q;  // on the first and on the second triangle
};

inline std::array<FeaturePair, 15> triangle_feature_pairs(const Triangle& s, const Triangle& t) {
  std::array<FeaturePair, 15> out;
  int n = 0;
  for (int i = 0; i < 3; ++i) {
    const Vec3 q = closest_point_on_triangle(s[i], t);
    out[n++] = {kern::norm(s[i] - q), s[i], q};
  }
  for (int i = 0; i < 3; ++i) {
    const Vec3 p = closest_point_on_triangle(t[i], s);
    out[n++] = {kern::norm(t[i] - p), p, t[i]};
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      Vec3 p, q;
      closest_points_segments(s[i], s[(i + 1) % 3], t[j], t[(j + 1) % 3], p, q);
      out[n++] = {kern::norm(p - q), p, q};
    }
  }
  return out;
}

// Exact: the closed triangles share at least one point.
inline bool triangles_intersect(const Triangle& s, const Triangle& t) {
  return tri_detail::edge_hits(s, t, /*stop_at_first=*/true).any;
}

struct TriangleDistance {
  double distance = 0.0;   // 0 when the triangles intersect
  bool intersect = false;  // exact
  Vec3 p, q;               // closest pair on s and on t (p == q, a common point, when intersecting)
};

namespace tri_detail {

// An approximate common point of two intersecting triangles, for contact reporting: the mean,
// over the edges found to meet the other triangle, of a point of that edge lying on the other
// triangle. The intersection of two triangles is convex, so the mean lies in it too (up to
// rounding). For each such edge the candidates are where it crosses the other triangle's plane
// and, because that crossing is ill-conditioned when the edge lies (nearly) in the plane, also
// its endpoints and its closest points to the other triangle's edges; the candidate nearest to
// the other triangle wins and is paired with its closest point there.
inline Vec3 common_point(const Triangle& s, const Triangle& t, const EdgeHits& h) {
  Vec3 sum{};
  int count = 0;
  auto add_edges = [&](const Triangle& from, const std::array<bool, 3>& hits,
                       const std::array<int, 3>& side, const Triangle& onto) {
    const Vec3 n = kern::cross(onto.b - onto.a, onto.c - onto.a);
    for (int i = 0; i < 3; ++i) {
      if (!hits[i]) continue;
      const int j = (i + 1) % 3;
      const Vec3 &p = from[i], &q = from[j];
      std::array<Vec3, 6> cand;
      int nc = 0;
      cand[nc++] = p;
      cand[nc++] = q;
      for (int k = 0; k < 3; ++k) {
        Vec3 on_edge, on_other;
        closest_points_segments(p, q, onto[k], onto[(k + 1) % 3], on_edge, on_other);
        cand[nc++] = on_edge;
      }
      if (!(side[i] == 0 && side[j] == 0)) {
        const double di = kern::dot(p - onto.a, n), dj = kern::dot(q - onto.a, n);
        cand[nc++] = p + ((di != dj) ? clamp01(di / (di - dj)) : 0.5) * (q - p);
      }
      Vec3 best_mid{};
      double best = std::numeric_limits<double>::infinity();
      for (int c = 0; c < nc; ++c) {
        const Vec3 foot = closest_point_on_triangle(cand[c], onto);
        const double d = kern::norm(cand[c] - foot);
        if (d < best) best = d, best_mid = 0.5 * (cand[c] + foot);
      }
      sum += best_mid;
      ++count;
    }
  };
  add_edges(s, h.s_edges, h.s_side, t);
  add_edges(t, h.t_edges, h.t_side, s);
  return (1.0 / count) * sum;  // h.any: at least one edge was hit
}

}  // namespace tri_detail

// Euclidean distance and a closest pair. Intersection is decided exactly first (distance 0 and
// an approximate common point); otherwise the minimum over the 15 feature pairs.
inline TriangleDistance triangle_distance(const Triangle& s, const Triangle& t) {
  TriangleDistance out;
  const tri_detail::EdgeHits h = tri_detail::edge_hits(s, t, /*stop_at_first=*/false);
  if (h.any) {
    out.intersect = true;
    out.distance = 0.0;
    out.p = out.q = tri_detail::common_point(s, t, h);
    return out;
  }
  out.distance = std::numeric_limits<double>::infinity();
  for (const FeaturePair& f : triangle_feature_pairs(s, t)) {
    if (f.distance < out.distance) out.distance = f.distance, out.p = f.p, out.q = f.q;
  }
  return out;
}

}  // namespace s3d::ref

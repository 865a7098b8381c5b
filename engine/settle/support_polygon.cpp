#include "support_polygon.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace s3d {
namespace {

double cross2(Vec3 o, Vec3 a, Vec3 b) { return (a.x - o.x) * (b.z - o.z) - (a.z - o.z) * (b.x - o.x); }

// Andrew's monotone chain on (x, z); points within tol of each other count once. Deterministic:
// ties in the sort are broken by index.
std::vector<int> convex_hull(const std::vector<Vec3>& p, double tol) {
  std::vector<int> idx(p.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::sort(idx.begin(), idx.end(), [&](int i, int j) {
    if (p[i].x != p[j].x) return p[i].x < p[j].x;
    if (p[i].z != p[j].z) return p[i].z < p[j].z;
    return i < j;
  });
  std::vector<int> unique;
  for (int i : idx) {
    bool dup = false;
    for (int u : unique)
      if (std::hypot(p[i].x - p[u].x, p[i].z - p[u].z) <= tol) dup = true;
    if (!dup) unique.push_back(i);
  }
  if (unique.size() < 3) return unique;
  std::vector<int> hull(2 * unique.size());
  std::size_t k = 0;
  // Collinear points (cross within tol x length) are dropped: they add no corner.
  auto turn = [&](int o, int a, int b) {
    const double len = std::hypot(p[b].x - p[o].x, p[b].z - p[o].z);
    return cross2(p[o], p[a], p[b]) > tol * len;
  };
  for (int i : unique) {
    while (k >= 2 && !turn(hull[k - 2], hull[k - 1], i)) --k;
    hull[k++] = i;
  }
  for (std::size_t n = unique.size() - 1, t = k + 1; n-- > 0;) {
    const int i = unique[n];
    while (k >= t && !turn(hull[k - 2], hull[k - 1], i)) --k;
    hull[k++] = i;
  }
  hull.resize(k - 1);
  return hull;
}

}  // namespace

SupportDecision decide_support(const std::vector<Vec3>& points, Vec3 cg, double tol) {
  SupportDecision d;
  d.hull = convex_hull(points, tol);
  const std::vector<int>& h = d.hull;
  if (h.size() >= 3) {
    // Inside (or on the boundary within tol) of the counter-clockwise polygon?
    bool inside = true;
    for (std::size_t i = 0; i < h.size() && inside; ++i) {
      const Vec3 a = points[h[i]], b = points[h[(i + 1) % h.size()]];
      const double len = std::hypot(b.x - a.x, b.z - a.z);
      if (cross2(a, b, cg) < -tol * len) inside = false;
    }
    if (inside) {
      d.kind = SupportDecision::Kind::stable;
      return d;
    }
  }
  if (h.size() == 1) {
    d.kind = SupportDecision::Kind::pivot;
    d.a = h[0];
    return d;
  }
  // Nearest part of the polygon's boundary (an open chain for two points).
  const std::size_t edges = h.size() == 2 ? 1 : h.size();
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < edges; ++i) {
    const int ia = h[i], ib = h[(i + 1) % h.size()];
    const Vec3 a = points[ia], b = points[ib];
    const double ex = b.x - a.x, ez = b.z - a.z;
    const double ee = ex * ex + ez * ez;
    const double t = ee > 0.0 ? ((cg.x - a.x) * ex + (cg.z - a.z) * ez) / ee : 0.0;
    const double tc = std::clamp(t, 0.0, 1.0);
    const double dist = std::hypot(cg.x - (a.x + tc * ex), cg.z - (a.z + tc * ez));
    if (dist < best) {
      best = dist;
      if (t <= 0.0) {
        d.kind = SupportDecision::Kind::pivot;
        d.a = ia;
        d.b = -1;
      } else if (t >= 1.0) {
        d.kind = SupportDecision::Kind::pivot;
        d.a = ib;
        d.b = -1;
      } else {
        d.kind = SupportDecision::Kind::hinge;
        d.a = ia;
        d.b = ib;
      }
    }
  }
  return d;
}

double contact_plane_slope(Vec3 a, Vec3 b, Vec3 c) {
  const Vec3 n = kern::cross(b - a, c - a);
  const double len = kern::norm(n);
  if (!(len > 0.0)) return 0.0;
  return std::acos(std::min(1.0, std::fabs(n.y) / len));
}

}  // namespace s3d

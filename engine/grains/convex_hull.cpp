// Convex shapes: the hull of a point set (Qhull), the convexity test, and decimation of dense
// convex scans by vertex clustering and re-hulling.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <limits>
#include <optional>
#include <stdexcept>

#include "icosphere.h"
#include "shape_mesh.h"

#include "qhull_hull.h"

namespace s3d {
namespace {

[[noreturn]] void refuse(const std::string& where, const std::string& what) {
  throw ShapeError(where.empty() ? what : where + ": " + what);
}

// Position of a direction in the icosphere's triangle order at `levels` refinements: the base
// face containing it, then at each level the child containing it, numbered as make_icosphere
// numbers children (4t .. 4t+3). Sorting by this key is a space-filling order on the sphere in
// which runs of consecutive keys are compact, the property the engine's patches rely on.
std::uint64_t icosphere_key(Vec3 d, int levels) {
  static const Icosphere base = make_icosphere(0);
  // How far inside the spherical triangle the direction is (positive inside; the largest wins
  // on shared borders, where rounding would otherwise decide).
  auto inside = [&](Vec3 a, Vec3 b, Vec3 c) {
    return std::min(
        {kern::dot(d, kern::cross(a, b)), kern::dot(d, kern::cross(b, c)), kern::dot(d, kern::cross(c, a))});
  };
  std::uint64_t key = 0;
  double best = -INFINITY;
  Vec3 a{}, b{}, c{};
  for (std::size_t t = 0; t < base.topology.triangles.size(); ++t) {
    const Triangle& tri = base.topology.triangles[t];
    const Vec3 p = base.vertices[tri.v[0]], q = base.vertices[tri.v[1]], r = base.vertices[tri.v[2]];
    if (const double s = inside(p, q, r); s > best) {
      best = s;
      key = t;
      a = p;
      b = q;
      c = r;
    }
  }
  for (int level = 0; level < levels; ++level) {
    const Vec3 ab = kern::normalized(a + b), bc = kern::normalized(b + c), ca = kern::normalized(c + a);
    const Vec3 children[4][3] = {{a, ab, ca}, {b, bc, ab}, {c, ca, bc}, {ab, bc, ca}};
    int chosen = 0;
    best = -INFINITY;
    for (int k = 0; k < 4; ++k)
      if (const double s = inside(children[k][0], children[k][1], children[k][2]); s > best) {
        best = s;
        chosen = k;
      }
    key = 4 * key + static_cast<std::uint64_t>(chosen);
    a = children[chosen][0];
    b = children[chosen][1];
    c = children[chosen][2];
  }
  return key;
}

// Orders triangles along the icosphere key of their centroid's direction from the bounding box's
// centre, with coordinates divided by the box's half-extents first so that an elongated shape's
// triangles spread over the whole sphere as a sphere's would.
void order_spatially(ShapeMesh& shape) {
  Aabb box;
  for (const Vec3& v : shape.vertices) box.grow(v);
  const Vec3 centre = 0.5 * (box.lo + box.hi), half = 0.5 * (box.hi - box.lo);
  const std::size_t n = shape.triangles.size();
  int levels = 1;  // enough that a leaf of the key holds about one triangle
  while (levels < 13 && 20.0 * std::pow(4.0, levels - 1) < static_cast<double>(n)) ++levels;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(n);
  for (std::uint32_t t = 0; t < n; ++t) {
    const Triangle& tri = shape.triangles[t];
    const Vec3 mid =
        (1.0 / 3.0) * (shape.vertices[tri.v[0]] + shape.vertices[tri.v[1]] + shape.vertices[tri.v[2]]);
    const Vec3 rel = mid - centre;
    const Vec3 scaled{half.x > 0 ? rel.x / half.x : 0.0, half.y > 0 ? rel.y / half.y : 0.0,
                      half.z > 0 ? rel.z / half.z : 0.0};
    keyed[t] = {icosphere_key(kern::normalized(scaled), levels), t};
  }
  std::sort(keyed.begin(), keyed.end());  // ties by input index: deterministic
  std::vector<Triangle> ordered(n);
  for (std::size_t k = 0; k < n; ++k) ordered[k] = shape.triangles[keyed[k].second];
  shape.triangles = std::move(ordered);
}

}  // namespace

ShapeMesh convex_hull(std::span<const Vec3> points, const std::string& where) {
  if (points.size() < 4)
    refuse(where, "convex hull of " + std::to_string(points.size()) + " points (needs at least 4)");
  if (points.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    refuse(where, "too many points for a convex hull");
  std::vector<double> coordinates;
  coordinates.reserve(3 * points.size());
  for (const Vec3& p : points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      refuse(where, "convex hull of a non-finite point");
    coordinates.insert(coordinates.end(), {p.x, p.y, p.z});
  }
  const int n = static_cast<int>(points.size());
  QhullHull qhull(coordinates.data(), n);  // triangulated output
  const int exit_code = qhull.exit_code();
  qhT* qh = qhull.qh();
  ShapeMesh hull;
  hull.name = "hull";
  hull.origin = where;
  if (exit_code == 0) {
    facetT* facet;
    vertexT* vertex;
    vertexT** vertexp;
    // Hull vertices keep the order of their input points.
    std::vector<std::uint32_t> new_index(points.size(), ~std::uint32_t{0});
    FORALLvertices { new_index[static_cast<std::size_t>(qh_pointid(qh, vertex->point))] = 0; }
    for (std::size_t i = 0; i < points.size(); ++i)
      if (new_index[i] == 0) {
        new_index[i] = static_cast<std::uint32_t>(hull.vertices.size());
        hull.vertices.push_back(points[i]);
      }
    FORALLfacets {
      Triangle t{};
      int k = 0;
      FOREACHvertex_(facet->vertices) {
        if (k < 3) t.v[k] = new_index[static_cast<std::size_t>(qh_pointid(qh, vertex->point))];
        ++k;
      }
      if (k != 3) continue;  // cannot happen with Qt (every facet is a triangle)
      // Qhull lists a simplicial facet's vertices by id, not by orientation: orient by its normal.
      const Vec3 a = hull.vertices[t.v[0]], b = hull.vertices[t.v[1]], c = hull.vertices[t.v[2]];
      const Vec3 outward{facet->normal[0], facet->normal[1], facet->normal[2]};
      if (kern::dot(kern::cross(b - a, c - a), outward) < 0.0) std::swap(t.v[1], t.v[2]);
      hull.triangles.push_back(t);
    }
  }
  if (exit_code != 0 || hull.triangles.size() < 4)
    refuse(where, "the points span no volume (coincident, collinear or coplanar; Qhull error " +
                      std::to_string(exit_code) + ")");
  order_spatially(hull);
  return hull;
}

bool is_convex(const ShapeMesh& shape, double rel_tol) {
  Aabb box;
  for (const Vec3& v : shape.vertices) box.grow(v);
  const double tol = rel_tol * kern::norm(box.hi - box.lo);
  for (const Triangle& t : shape.triangles) {
    const Vec3 a = shape.vertices[t.v[0]];
    const Vec3 normal = kern::normalized(kern::cross(shape.vertices[t.v[1]] - a, shape.vertices[t.v[2]] - a));
    if (kern::norm2(normal) == 0.0) continue;  // degenerate: no plane (check_shape reports it)
    for (const Vec3& v : shape.vertices)
      if (kern::dot(normal, v - a) > tol) return false;
  }
  return true;
}

namespace {

// One vertex per occupied grid cell of size `cell` (anchored at the box's low corner): the one
// farthest from the box's centre, the cell's best contribution to the shape's extent.
std::vector<Vec3> cluster_vertices(std::span<const Vec3> vertices, const Aabb& box, double cell) {
  const Vec3 centre = 0.5 * (box.lo + box.hi);
  struct Entry {
    std::uint64_t cell;
    double distance2;
    std::uint32_t index;
  };
  std::vector<Entry> entries(vertices.size());
  for (std::uint32_t i = 0; i < vertices.size(); ++i) {
    const Vec3 r = vertices[i] - box.lo;
    // 21 bits per axis: the search never uses cells smaller than a millionth of the box.
    auto coord = [&](double x) {
      return std::min<std::uint64_t>(static_cast<std::uint64_t>(x / cell), 0x1FFFFF);
    };
    entries[i] = {coord(r.x) << 42 | coord(r.y) << 21 | coord(r.z), kern::norm2(vertices[i] - centre), i};
  }
  std::sort(entries.begin(), entries.end(), [](const Entry& p, const Entry& q) {
    if (p.cell != q.cell) return p.cell < q.cell;
    if (p.distance2 != q.distance2) return p.distance2 > q.distance2;
    return p.index < q.index;
  });
  std::vector<std::uint32_t> kept;
  for (std::size_t k = 0; k < entries.size(); ++k)
    if (k == 0 || entries[k].cell != entries[k - 1].cell) kept.push_back(entries[k].index);
  // The extreme vertices along each axis too, so that the bounding box (and the sieve diameter
  // measured from it) survives exactly, however coarse the cells.
  std::uint32_t extreme[6] = {0, 0, 0, 0, 0, 0};
  for (std::uint32_t i = 0; i < vertices.size(); ++i) {
    const Vec3 p = vertices[i];
    if (p.x < vertices[extreme[0]].x) extreme[0] = i;
    if (p.x > vertices[extreme[1]].x) extreme[1] = i;
    if (p.y < vertices[extreme[2]].y) extreme[2] = i;
    if (p.y > vertices[extreme[3]].y) extreme[3] = i;
    if (p.z < vertices[extreme[4]].z) extreme[4] = i;
    if (p.z > vertices[extreme[5]].z) extreme[5] = i;
  }
  kept.insert(kept.end(), std::begin(extreme), std::end(extreme));
  std::sort(kept.begin(), kept.end());  // input order, for a deterministic hull
  kept.erase(std::unique(kept.begin(), kept.end()), kept.end());
  std::vector<Vec3> out;
  out.reserve(kept.size());
  for (std::uint32_t i : kept) out.push_back(vertices[i]);
  return out;
}

}  // namespace

ShapeMesh decimate_to(const ShapeMesh& convex, std::size_t max_triangles) {
  if (max_triangles < 4) throw std::invalid_argument("decimate_to: a solid needs at least 4 triangles");
  if (convex.triangles.size() <= max_triangles) return convex;
  const std::string where = convex.origin.empty() ? convex.name : convex.origin;
  Aabb box;
  for (const Vec3& v : convex.vertices) box.grow(v);
  const double diagonal = kern::norm(box.hi - box.lo);
  // The hull at a cell size, or nothing when the cells leave too few points for a solid.
  auto hull_at = [&](double cell) -> std::optional<ShapeMesh> {
    const std::vector<Vec3> kept = cluster_vertices(convex.vertices, box, cell);
    try {
      return convex_hull(kept, where);
    } catch (const ShapeError&) {
      return std::nullopt;
    }
  };
  auto fits = [&](const std::optional<ShapeMesh>& h) { return h && h->triangles.size() <= max_triangles; };
  // A hull with T triangles has T/2 + 2 vertices; one per cell of the surface's area A gives the
  // first guess A / cell^2 = T / 2.
  const double area = shape_properties(convex).area;
  double coarse = std::sqrt(2.0 * area / static_cast<double>(max_triangles));
  coarse = std::clamp(coarse, 1e-6 * diagonal, diagonal);
  std::optional<ShapeMesh> best = hull_at(coarse);
  double fine = coarse;
  if (fits(best)) {
    // Refine until the hull no longer fits: then (fine, coarse] brackets the finest fitting size.
    for (;;) {
      fine = 0.5 * fine;
      if (fine < 1e-6 * diagonal) return *best;
      std::optional<ShapeMesh> h = hull_at(fine);
      if (!fits(h)) break;
      coarse = fine;
      best = std::move(h);
    }
  } else {
    while (!fits(best)) {
      fine = coarse;
      coarse *= 2.0;
      if (coarse > 2.0 * diagonal)
        refuse(where, "cannot decimate to " + std::to_string(max_triangles) + " triangles");
      best = hull_at(coarse);
    }
  }
  // Bisection (geometric) of the cell size down to 1 %.
  while (coarse / fine > 1.01) {
    const double mid = std::sqrt(coarse * fine);
    std::optional<ShapeMesh> h = hull_at(mid);
    if (fits(h)) {
      coarse = mid;
      best = std::move(h);
    } else {
      fine = mid;
    }
  }
  best->name = convex.name;
  best->origin = convex.origin;
  return *best;
}

}  // namespace s3d

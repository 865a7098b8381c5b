// Parametric grain families on the icosphere: ellipsoid, superellipsoid, dial-a-sand-grain. The
// ellipsoid and superellipsoid map each icosphere direction to one surface point, so their meshes
// have the icosphere's vertex count, triangle slots and patch order, and their resolution follows
// the same refinement level as the paper's grains; the sand grain is the hull of such points.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <unordered_map>

#include "icosphere.h"
#include "rng.h"
#include "shape_mesh.h"

namespace s3d {
namespace {

// Relative semi-axes scaled so that the largest is 1.
Vec3 unit_semi_axes(std::array<double, 3> ratios) {
  for (double r : ratios)
    if (!(r > 0.0) || !std::isfinite(r))
      throw std::invalid_argument("axis ratios must be positive and finite");
  const double largest = std::max({ratios[0], ratios[1], ratios[2]});
  return {ratios[0] / largest, ratios[1] / largest, ratios[2] / largest};
}

ShapeMesh icosphere_mesh(const Icosphere& ico, std::string name) {
  ShapeMesh shape;
  shape.name = std::move(name);
  shape.vertices = ico.vertices;
  shape.triangles = ico.topology.triangles;
  return shape;
}

// Lawson-style flips: an edge whose neighbouring triangle's far vertex lies above the triangle's
// plane (a reflex edge) is replaced by the other diagonal of the two triangles' quad. Each flip
// adds the tetrahedron between the diagonals to the volume, so flips cannot cycle. The two
// triangles keep their slots, so the patch order survives. Returns false if a reflex edge could
// not be flipped (its other diagonal is already an edge, or the flip would fold a triangle over)
// or the flips did not settle.
bool flip_reflex_edges(ShapeMesh& shape) {
  Aabb box;
  for (const Vec3& v : shape.vertices) box.grow(v);
  const double tol = 1e-12 * kern::norm(box.hi - box.lo);
  auto key = [](std::uint32_t a, std::uint32_t b) {
    return std::uint64_t{std::min(a, b)} << 32 | std::max(a, b);
  };
  std::unordered_map<std::uint64_t, std::array<std::uint32_t, 2>> edge_triangles;
  std::vector<std::uint64_t> pending;
  for (std::uint32_t t = 0; t < shape.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const std::uint64_t e = key(shape.triangles[t].v[k], shape.triangles[t].v[(k + 1) % 3]);
      auto [it, inserted] = edge_triangles.try_emplace(e, std::array<std::uint32_t, 2>{t, t});
      if (inserted)
        pending.push_back(e);
      else
        it->second[1] = t;
    }
  auto replace = [&](std::uint64_t e, std::uint32_t from, std::uint32_t to) {
    auto& pair = edge_triangles.at(e);
    (pair[0] == from ? pair[0] : pair[1]) = to;
  };
  std::size_t budget = 100 * edge_triangles.size();
  bool stuck = false;
  while (!pending.empty()) {
    if (budget-- == 0) return false;
    const std::uint64_t e = pending.back();
    pending.pop_back();
    const auto found = edge_triangles.find(e);
    if (found == edge_triangles.end()) continue;  // flipped away since it was queued
    const std::uint32_t t1 = found->second[0], t2 = found->second[1];
    // In t1 the edge runs a -> b and c is the third corner; t2 runs b -> a with third corner d.
    const Triangle& first = shape.triangles[t1];
    int k = 0;
    while (key(first.v[k], first.v[(k + 1) % 3]) != e) ++k;
    const std::uint32_t a = first.v[k], b = first.v[(k + 1) % 3], c = first.v[(k + 2) % 3];
    const Triangle& second = shape.triangles[t2];
    std::uint32_t d = second.v[0];
    for (std::uint32_t v : second.v)
      if (v != a && v != b) d = v;
    const Vec3 pa = shape.vertices[a];
    const Vec3 normal = kern::normalized(kern::cross(shape.vertices[b] - pa, shape.vertices[c] - pa));
    if (kern::dot(normal, shape.vertices[d] - pa) <= tol) continue;  // convex (or flat) edge
    // The flip must keep both new triangles facing the way the old pair faced: in a nearly flat
    // region the quad can be non-convex, and its other diagonal would fold one triangle over.
    const Vec3 pb = shape.vertices[b], pc = shape.vertices[c], pd = shape.vertices[d];
    const Vec3 facing = normal + kern::normalized(kern::cross(pa - pb, pd - pb));
    if (edge_triangles.contains(key(c, d)) || kern::dot(kern::cross(pa - pc, pd - pc), facing) <= 0.0 ||
        kern::dot(kern::cross(pb - pd, pc - pd), facing) <= 0.0) {
      stuck = true;
      continue;
    }
    shape.triangles[t1] = {{c, a, d}};
    shape.triangles[t2] = {{d, b, c}};
    replace(key(a, d), t2, t1);
    replace(key(b, c), t1, t2);
    edge_triangles.erase(found);
    edge_triangles.emplace(key(c, d), std::array<std::uint32_t, 2>{t1, t2});
    pending.insert(pending.end(), {key(c, a), key(a, d), key(d, b), key(b, c)});
  }
  return !stuck;
}

// The pushed-out points lie on a convex surface, but the icosphere's triangulation, made for a
// sphere, folds inward along some edges of a superellipsoid (vertices up to 0.3 % of the size
// above a face plane at p = 4, level 4; 15 % for the octahedron, p = 1). Flipping those edges
// makes it convex while keeping the vertices (one per icosphere direction) and the triangle
// slots; should that ever fail, the shape is the hull of its points.
ShapeMesh make_convex(ShapeMesh shape) {
  if (is_convex(shape, 1e-9)) return shape;
  if (flip_reflex_edges(shape) && is_convex(shape, 1e-9)) {
    // Folds within a flat region escape the plane test; the full check sees them.
    try {
      check_shape(shape, shape.name);
      return shape;
    } catch (const ShapeError&) {
    }
  }
  ShapeMesh hull = convex_hull(shape.vertices, shape.name);
  hull.name = std::move(shape.name);
  hull.origin.clear();
  return hull;
}

}  // namespace

ShapeMesh ellipsoid_shape(int level, std::array<double, 3> axis_ratios) {
  const Vec3 axes = unit_semi_axes(axis_ratios);
  ShapeMesh shape = icosphere_mesh(make_icosphere(level), "ellipsoid");
  // An affine map takes the icosphere (a convex polyhedron) to a convex polyhedron: no hull needed.
  for (Vec3& v : shape.vertices) v = {axes.x * v.x, axes.y * v.y, axes.z * v.z};
  return shape;
}

ShapeMesh superellipsoid_shape(int level, std::array<double, 3> axis_ratios, double blockiness) {
  if (!(blockiness >= 1.0) || !std::isfinite(blockiness))
    throw std::invalid_argument("superellipsoid blockiness must be finite and at least 1 (convex)");
  const Vec3 axes = unit_semi_axes(axis_ratios);
  ShapeMesh shape = icosphere_mesh(make_icosphere(level), "superellipsoid");
  const double p = blockiness;
  for (Vec3& v : shape.vertices) {
    // The p-norm of the direction, as m * (sum (|u_i| / m)^p)^(1/p) with m the largest |u_i|, so
    // that large p neither underflows nor overflows. At p = 2 it is |u| = 1: the ellipsoid's mesh.
    const double m = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
    const double sum =
        std::pow(std::abs(v.x) / m, p) + std::pow(std::abs(v.y) / m, p) + std::pow(std::abs(v.z) / m, p);
    const double scale = 1.0 / (m * std::pow(sum, 1.0 / p));
    v = {axes.x * v.x * scale, axes.y * v.y * scale, axes.z * v.z * scale};
  }
  return make_convex(std::move(shape));
}

ShapeMesh sand_grain_shape(int level, double sphericity_param, double roundness, std::uint64_t seed) {
  if (!(sphericity_param > 0.0 && sphericity_param <= 1.0))
    throw std::invalid_argument("sand grain sphericity parameter must be in (0, 1]");
  if (!(roundness >= 0.0 && roundness <= 1.0))
    throw std::invalid_argument("sand grain roundness must be in [0, 1]");
  const Icosphere ico = make_icosphere(level);
  const Vec3 axes{1.0, std::sqrt(sphericity_param), sphericity_param};
  auto on_ellipsoid = [&](Vec3 u) { return Vec3{axes.x * u.x, axes.y * u.y, axes.z * u.z}; };

  // Corners: random directions (uniform on the sphere: z uniform, azimuth uniform) mapped onto the
  // ellipsoid. Draws whose hull passes closer than 0.3 to the centre (on the unit sphere, before
  // the map) are redrawn: they make lopsided caps rather than grains, and the radial blend below
  // needs the centre well inside. About one draw in 27 is redrawn; the seed fixes all of them.
  Rng rng(seed);
  std::vector<Vec3> directions(kSandGrainCorners);
  ShapeMesh angular;
  for (int attempt = 0;; ++attempt) {
    if (attempt == 1000) throw std::logic_error("sand grain: no acceptable corner set in 1000 draws");
    for (Vec3& d : directions) {
      const double z = rng.uniform(-1.0, 1.0), azimuth = rng.uniform(0.0, 2.0 * std::numbers::pi);
      const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
      d = {r * std::cos(azimuth), r * std::sin(azimuth), z};
    }
    ShapeMesh on_sphere = convex_hull(directions, "sand grain corners");
    double inradius = INFINITY;
    for (const Triangle& t : on_sphere.triangles) {
      const Vec3 a = on_sphere.vertices[t.v[0]];
      const Vec3 n =
          kern::normalized(kern::cross(on_sphere.vertices[t.v[1]] - a, on_sphere.vertices[t.v[2]] - a));
      inradius = std::min(inradius, kern::dot(n, a));
    }
    if (inradius < 0.3) continue;
    std::vector<Vec3> corners;
    for (const Vec3& d : directions) corners.push_back(on_ellipsoid(d));
    angular = convex_hull(corners, "sand grain corners");
    break;
  }
  // The angular form's face planes n.x = h (h > 0: the centre is inside).
  struct FacePlane {
    Vec3 normal;
    double offset;
  };
  std::vector<FacePlane> planes;
  for (const Triangle& t : angular.triangles) {
    const Vec3 a = angular.vertices[t.v[0]];
    const Vec3 n = kern::normalized(kern::cross(angular.vertices[t.v[1]] - a, angular.vertices[t.v[2]] - a));
    planes.push_back({n, kern::dot(n, a)});
  }
  // Radial blend per direction u: r_angular is where the ray leaves the polyhedron (the nearest
  // face plane it crosses), r_smooth where it leaves the ellipsoid.
  std::vector<Vec3> points;
  points.reserve(ico.vertices.size() + angular.vertices.size());
  for (const Vec3& u : ico.vertices) {
    double r_angular = INFINITY;
    for (const FacePlane& f : planes)
      if (const double c = kern::dot(f.normal, u); c > 0.0) r_angular = std::min(r_angular, f.offset / c);
    const double r_smooth = 1.0 / std::sqrt(u.x * u.x / (axes.x * axes.x) + u.y * u.y / (axes.y * axes.y) +
                                            u.z * u.z / (axes.z * axes.z));
    points.push_back(((1.0 - roundness) * r_angular + roundness * r_smooth) * u);
  }
  // The corners are on both surfaces, so they are on every blend: with them, roundness 0 gives
  // the polyhedron's sharp corners rather than ones cut at the icosphere's resolution.
  points.insert(points.end(), angular.vertices.begin(), angular.vertices.end());
  ShapeMesh grain = convex_hull(points, "sand grain");
  grain.name = "sand grain";
  grain.origin.clear();
  const Vec3 centroid = shape_properties(grain).centroid;
  for (Vec3& v : grain.vertices) v -= centroid;
  return grain;
}

}  // namespace s3d

// Shape descriptors from a grain's closed triangle surface: volume, centroid and the second-moment
// tensor by the divergence theorem (tetrahedra from the CG), principal axes from the tensor's
// eigenvectors, the convex hull's volume from Qhull.
#include "settle3d/grain_shape.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include <tbb/parallel_for.h>

#include "qhull_hull.h"

namespace s3d {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

// Principal second moments within this of each other, relative to the largest, count as equal (a
// cube's differ by the rounding of its vertices); kMomentFloor (mm^5) keeps the tie positive for
// a grain whose moments are all zero.
constexpr double kEqualMomentRel = 1e-6;
constexpr double kMomentFloor = 1e-300;

// Axes from faces: scores (lengths of unit normals projected off an axis, dimensionless) within
// kScoreTie of the best tie, and then a face must be larger than the best by the fraction
// kAreaTieRel to win, so that rounding of equal faces leaves the first one chosen.
constexpr double kScoreTie = 1e-9;
constexpr double kAreaTieRel = 1e-9;

// A chosen projected normal shorter than this (dimensionless, from a unit normal) lies along the
// axis it was projected off: it gives no direction.
constexpr double kParallelNormalLength = 1e-9;

// Convex-hull volume of the points (x, y, z interleaved), or nothing when Qhull fails (fewer than
// four points, all in a plane, precision trouble). Qhull's reentrant library keeps its state in
// `qh`, so grains can be hulled in parallel.
std::optional<double> hull_volume(std::vector<double> points) {
  const int n = static_cast<int>(points.size() / 3);
  if (n < 4) return std::nullopt;
  QhullHull hull(points.data(), n);
  if (!hull.ok()) return std::nullopt;
  qhT* qh = hull.qh();
  qh_getarea(qh, qh->facet_list);
  if (qh->totvol > 0.0 && std::isfinite(qh->totvol)) return qh->totvol;
  return std::nullopt;
}

// An axis has no sense: the representative points up (y >= 0; on the horizontal, x >= 0, then z).
std::array<double, 3> up(const Vector3d& v) {
  Vector3d u = v.normalized();
  const bool flip = u.y() < 0.0 || (u.y() == 0.0 && (u.x() < 0.0 || (u.x() == 0.0 && u.z() < 0.0)));
  if (flip) u = -u;
  return {u.x(), u.y(), u.z()};
}

double degrees(double radians) { return radians * 180.0 / std::numbers::pi; }

ShapeStatistic statistic(const std::vector<double>& values) {
  ShapeStatistic s;
  if (values.empty()) return s;
  double sum = 0.0;
  for (double v : values) sum += v;
  s.mean = sum / static_cast<double>(values.size());
  if (values.size() > 1) {
    double sq = 0.0;
    for (double v : values) sq += (v - s.mean) * (v - s.mean);
    s.sd = std::sqrt(sq / static_cast<double>(values.size() - 1));
  }
  return s;
}

}  // namespace

GrainShape grain_shape(const Pack& pack, std::size_t grain) {
  const PackGrain& g = pack.grains[grain];
  const Vector3d ref(g.cg[0], g.cg[1], g.cg[2]);
  // Returns a vector, not an Eigen expression (which would refer to the lambda's temporaries).
  auto vertex = [&](std::uint32_t i) -> Vector3d {
    const auto p = pack.vertex(grain, i);
    return Vector3d(p[0], p[1], p[2]) - ref;
  };
  // Tetrahedra (ref, a, b, c): volume a.(b x c)/6, first moment V (a+b+c)/4, second moment
  // V/20 (aa' + bb' + cc' + ss'), s = a + b + c (the simplex's moments with one corner at 0).
  double volume = 0.0, area = 0.0;
  Vector3d first = Vector3d::Zero();
  Matrix3d second = Matrix3d::Zero();
  for (const auto& t : pack.triangles_of(grain)) {
    const Vector3d a = vertex(t[0]), b = vertex(t[1]), c = vertex(t[2]);
    const double v = a.dot(b.cross(c)) / 6.0;
    const Vector3d s = a + b + c;
    volume += v;
    first += v * s / 4.0;
    second += v / 20.0 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  GrainShape shape;
  if (!(volume > 0.0) || !(area > 0.0)) return shape;  // not a closed, outward surface: all zero
  const Vector3d centroid = first / volume;
  const Matrix3d central = second - volume * centroid * centroid.transpose();
  const Eigen::SelfAdjointEigenSolver<Matrix3d> eigen(central);  // eigenvalues ascending
  Vector3d axis[3] = {eigen.eigenvectors().col(2), eigen.eigenvectors().col(1), eigen.eigenvectors().col(0)};
  // Equal second moments (a cube, a regular tetrahedron, a prism of square section) leave the
  // axes in that eigenspace arbitrary: Eigen's pick made identical cubes' extents differ. There
  // the axes come from the grain itself: the normal of its largest face (the first of equal
  // ones) in the degenerate subspace, then the face normal most perpendicular to it.
  const Vector3d value(eigen.eigenvalues()(2), eigen.eigenvalues()(1), eigen.eigenvalues()(0));
  const double tie = kEqualMomentRel * std::max(value(0), kMomentFloor);
  const bool all_equal = value(0) - value(2) <= tie, top_equal = value(0) - value(1) <= tie,
             bottom_equal = value(1) - value(2) <= tie;
  if (all_equal || top_equal || bottom_equal) {
    std::vector<std::pair<Vector3d, double>> faces;  // unit normal, area
    for (const auto& t : pack.triangles_of(grain)) {
      const Vector3d a = vertex(t[0]), b = vertex(t[1]), c = vertex(t[2]);
      const Vector3d n = (b - a).cross(c - a);
      if (n.norm() > 0.0) faces.emplace_back(n.normalized(), 0.5 * n.norm());
    }
    // The face whose normal, projected off `away` (unit, or zero for none), is longest after
    // `score`; ties (within kScoreTie) to the larger face, then to the first.
    auto pick = [&](const Vector3d& away, auto score) -> Vector3d {
      Vector3d best = Vector3d::Zero();
      double best_score = -1.0, best_area = -1.0;
      for (const auto& [n, a] : faces) {
        const Vector3d in = n - n.dot(away) * away;
        const double sc = score(in);
        if (sc > best_score + kScoreTie || (sc > best_score - kScoreTie && a > best_area * (1.0 + kAreaTieRel))) {
          best_score = sc;
          best_area = a;
          best = in;
        }
      }
      return best.norm() > kParallelNormalLength ? Vector3d(best.normalized()) : Vector3d::Zero();
    };
    if (all_equal) {
      const Vector3d a0 = pick(Vector3d::Zero(), [](const Vector3d&) { return 0.0; });
      const Vector3d a1 = pick(a0, [](const Vector3d& in) { return in.norm(); });
      if (a0.norm() > 0.0 && a1.norm() > 0.0) {
        axis[0] = a0;
        axis[1] = a1;
        axis[2] = a0.cross(a1);
      }
    } else {
      // The distinct axis stays; the two equal ones are chosen in the plane normal to it.
      const int distinct = top_equal ? 2 : 0, u = top_equal ? 0 : 1, w = top_equal ? 1 : 2;
      const Vector3d keep = axis[distinct];
      const Vector3d in_plane = pick(keep, [](const Vector3d& in) { return in.norm(); });
      if (in_plane.norm() > 0.0) {
        axis[u] = in_plane;
        axis[w] = keep.cross(in_plane);
      }
    }
  }
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  std::vector<double> points;
  const std::uint32_t vertex_count = pack.vertex_count(grain);
  points.reserve(3 * std::size_t{vertex_count});
  for (std::uint32_t i = 0; i < vertex_count; ++i) {
    const Vector3d p = vertex(i);
    const double proj[3] = {p.dot(axis[0]), p.dot(axis[1]), p.dot(axis[2])};
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], proj[k]);
      hi[k] = std::max(hi[k], proj[k]);
    }
    points.insert(points.end(), {p.x(), p.y(), p.z()});
  }
  // L >= I >= S always: the extents sorted, each with its axis (the moments' order and the
  // extents' can differ for odd shapes; before, I/L or S/I could exceed 1).
  std::array<int, 3> order{0, 1, 2};
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return hi[a] - lo[a] > hi[b] - lo[b]; });
  for (int k = 0; k < 3; ++k) shape.extents_mm[k] = hi[order[k]] - lo[order[k]];
  const Vector3d major = axis[order[0]], minor = axis[order[2]];
  shape.sphericity = std::cbrt(std::numbers::pi) * std::pow(6.0 * volume, 2.0 / 3.0) / area;
  shape.elongation = shape.extents_mm[1] / shape.extents_mm[0];
  shape.flatness = shape.extents_mm[2] / shape.extents_mm[1];
  if (const std::optional<double> hull = hull_volume(std::move(points)))
    shape.convexity = std::min(1.0, volume / *hull);  // a convex grain's hull is itself, up to rounding
  shape.long_axis = up(major);
  shape.short_axis = up(minor);
  shape.long_axis_plunge_deg = degrees(std::asin(std::clamp(shape.long_axis[1], 0.0, 1.0)));
  shape.short_axis_from_vertical_deg = degrees(std::acos(std::clamp(shape.short_axis[1], 0.0, 1.0)));
  return shape;
}

FabricTensor fabric_tensor(const std::vector<std::array<double, 3>>& axes) {
  FabricTensor t;
  t.grains = axes.size();
  if (axes.empty()) return t;
  Matrix3d f = Matrix3d::Zero();
  for (const auto& n : axes) {
    const Vector3d v(n[0], n[1], n[2]);
    f += v * v.transpose();
  }
  f /= static_cast<double>(axes.size());
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) t.f[r][c] = f(r, c);
  const Eigen::SelfAdjointEigenSolver<Matrix3d> eigen(f, Eigen::EigenvaluesOnly);
  for (int k = 0; k < 3; ++k) t.eigenvalues[k] = eigen.eigenvalues()(2 - k);
  return t;
}

PackShapes analyze_shapes(const Pack& pack, const std::vector<double>& grain_volume_in_box) {
  PackShapes out;
  out.per_grain.resize(pack.grains.size());
  tbb::parallel_for(std::size_t{0}, pack.grains.size(), [&](std::size_t g) { out.per_grain[g] = grain_shape(pack, g); });

  // Groups: each kind of the scene (named by its type; a second kind of one type gets its index),
  // then all grains together; only grains with volume in the box.
  const std::size_t kinds = pack.scene.grains.size();
  std::vector<std::vector<std::size_t>> members(kinds + 1);
  for (std::size_t g = 0; g < pack.grains.size(); ++g) {
    if (!(g < grain_volume_in_box.size() && grain_volume_in_box[g] > 0.0)) continue;
    members[pack.grains[g].kind].push_back(g);
    members[kinds].push_back(g);
  }
  for (std::size_t k = 0; k <= kinds; ++k) {
    if (members[k].empty()) continue;
    ShapeGroup group;
    if (k == kinds) {
      group.name = "all";
    } else {
      group.name = pack.scene.grains[k].type;
      bool shared = false;
      for (std::size_t other = 0; other < kinds; ++other)
        shared = shared || (other != k && pack.scene.grains[other].type == group.name);
      if (shared) {
        group.name += '_';
        group.name += std::to_string(k);
      }
    }
    group.grains = members[k].size();
    std::vector<double> sph, elo, fla, con;
    std::vector<std::array<double, 3>> longs, shorts;
    for (std::size_t g : members[k]) {
      const GrainShape& s = out.per_grain[g];
      sph.push_back(s.sphericity);
      elo.push_back(s.elongation);
      fla.push_back(s.flatness);
      if (s.convexity) con.push_back(*s.convexity);
      longs.push_back(s.long_axis);
      shorts.push_back(s.short_axis);
    }
    group.sphericity = statistic(sph);
    group.elongation = statistic(elo);
    group.flatness = statistic(fla);
    group.convexity = statistic(con);
    group.long_axes = fabric_tensor(longs);
    group.short_axes = fabric_tensor(shorts);
    out.groups.push_back(group);
  }
  return out;
}

}  // namespace s3d

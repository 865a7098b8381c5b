#include "mesh_quality.h"

#include <tbb/parallel_for.h>

#include <algorithm>

#include "kernels/tet_quality.h"

namespace s3d {
namespace {

// Bins a user reads at a glance: radius ratios up to 3 are good elements, above 100 bad, above
// 1000 slivers; smallest dihedral angles below 5 degrees are what solvers warn about.
const std::vector<double> kRadiusRatioEdges = {1.0, 1.5, 2.0, 3.0, 10.0, 100.0, 1000.0};
const std::vector<double> kMinDihedralEdges = {0.0, 1.0, 5.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0};

void count_into(const std::vector<double>& edges, double value, std::vector<std::size_t>& counts) {
  // The bin whose lower edge is the last one <= value; values below the first edge go to bin 0.
  const auto it = std::upper_bound(edges.begin(), edges.end(), value);
  const std::size_t bin = it == edges.begin() ? 0 : static_cast<std::size_t>(it - edges.begin()) - 1;
  ++counts[bin];
}

}  // namespace

TetShapes measure_tet_shapes(const std::vector<double>& points, const std::vector<int>& tets) {
  const std::size_t n = tets.size() / 4;
  TetShapes out;
  out.radius_ratio.resize(n);
  out.min_dihedral_deg.resize(n);
  std::vector<double> max_dihedral(n);
  const auto node = [&](int i) {
    const double* p = points.data() + 3 * static_cast<std::size_t>(i);
    return kern::Vec3{p[0], p[1], p[2]};
  };
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t t) {
    const int* v = tets.data() + 4 * t;
    const kern::TetQuality q = kern::tet_quality(node(v[0]), node(v[1]), node(v[2]), node(v[3]));
    out.radius_ratio[t] = q.radius_ratio;
    out.min_dihedral_deg[t] = q.min_dihedral_deg;
    max_dihedral[t] = q.max_dihedral_deg;
  });

  MeshQuality& s = out.summary;
  s.radius_ratio_edges = kRadiusRatioEdges;
  s.min_dihedral_edges = kMinDihedralEdges;
  s.radius_ratio_counts.assign(kRadiusRatioEdges.size(), 0);
  s.min_dihedral_counts.assign(kMinDihedralEdges.size(), 0);
  if (n == 0) return out;
  s.min_dihedral_deg = 180.0;
  for (std::size_t t = 0; t < n; ++t) {
    count_into(kRadiusRatioEdges, out.radius_ratio[t], s.radius_ratio_counts);
    count_into(kMinDihedralEdges, out.min_dihedral_deg[t], s.min_dihedral_counts);
    s.radius_ratio_max = std::max(s.radius_ratio_max, out.radius_ratio[t]);
    s.min_dihedral_deg = std::min(s.min_dihedral_deg, out.min_dihedral_deg[t]);
    s.max_dihedral_deg = std::max(s.max_dihedral_deg, max_dihedral[t]);
    s.above_ratio_1000 += out.radius_ratio[t] > 1000.0;
    s.below_dihedral_5deg += out.min_dihedral_deg[t] < 5.0;
  }
  std::vector<double> sorted = out.radius_ratio;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(n / 2), sorted.end());
  s.radius_ratio_median = sorted[n / 2];
  return out;
}

}  // namespace s3d

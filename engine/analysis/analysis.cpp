#include "settle3d/analysis.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "box_clip.h"
#include "geometry.h"
#include "kernels/periodic_images.h"
#include "scene_box.h"

namespace s3d {

SortingCoefficients sorting_coefficients(std::vector<std::pair<double, double>> size_mass) {
  SortingCoefficients s;
  std::sort(size_mass.begin(), size_mass.end());
  double total = 0.0;
  for (const auto& [d, m] : size_mass) total += m;
  if (size_mass.empty() || !(total > 0.0)) return s;
  // Cumulative mass curve, finest first, with each grain's mass centred on its size (so that a
  // single size gives P25 = P75 = that size), interpolated linearly between grains.
  auto percentile = [&](double q) {
    double before = 0.0;
    double prev_d = size_mass.front().first, prev_c = 0.0;
    for (const auto& [d, m] : size_mass) {
      const double c = (before + 0.5 * m) / total;
      if (c >= q) {
        if (c == prev_c) return d;
        const double t = std::clamp((q - prev_c) / (c - prev_c), 0.0, 1.0);
        return prev_d + t * (d - prev_d);
      }
      before += m;
      prev_d = d;
      prev_c = c;
    }
    return size_mass.back().first;
  };
  s.p25_mm = percentile(0.25);
  s.p75_mm = percentile(0.75);
  s.paper_p75_over_p25 = s.p75_mm / s.p25_mm;
  s.trask_sqrt_q3_over_q1 = std::sqrt(s.paper_p75_over_p25);
  return s;
}

PackAnalysis analyze(const Pack& pack) {
  PackAnalysis a;
  const Scene& scene = pack.scene;
  const Aabb box = scene_box(scene);
  a.bulk_volume_mm3 = scene.box_size[0] * scene.box_size[1] * scene.box_size[2];
  a.grains_settled = pack.grains.size();

  const std::size_t n = pack.grains.size();
  a.grain_volume_in_box.assign(n, 0.0);
  a.grain_area_in_box.assign(n, 0.0);
  const kern::PeriodicImages images =
      kern::periodic_images(scene.box_size[0], scene.box_size[2], scene.sides == SidesMode::periodic);
  // Per grain in parallel, each into its own slot; sums are taken in id order afterwards, so the
  // figures are the same bit for bit with any thread count.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<Vec3> verts(pack.vertices_per_grain);
    for (std::size_t g = r.begin(); g != r.end(); ++g) {
      for (std::uint32_t i = 0; i < pack.vertices_per_grain; ++i) {
        const auto v = pack.vertex(g, i);
        verts[i] = {v[0], v[1], v[2]};
      }
      double volume = 0.0, area = 0.0;
      // Periodic sides: a grain that crosses a side also lies in the box at its image, so the box
      // is measured against the grain shifted by one box length either way.
      for (int k = 0; k < images.count; ++k) {
        const InsideMeasure m = measure_inside_box(verts, pack.triangles, box.translated(-images.shift[k]));
        volume += m.volume;
        area += m.area;
      }
      a.grain_volume_in_box[g] = volume;
      a.grain_area_in_box[g] = area;
    }
  });

  std::vector<double> class_mass;
  std::vector<std::pair<double, double>> size_mass;
  std::vector<std::size_t> class_offset;
  for (const GrainKind& kind : scene.grains) {
    class_offset.push_back(a.mass_percent.size());
    for (const SizeFraction& f : kind.fractions)
      a.mass_percent.push_back({kind.type, f.name, f.mass_percent, 0.0});
  }
  class_mass.assign(a.mass_percent.size(), 0.0);
  double total_mass = 0.0;
  for (std::size_t g = 0; g < n; ++g) {
    const double v = a.grain_volume_in_box[g];
    // A grain resting on the top face from above has zero volume inside: it is not in the box.
    if (!(v > 0.0)) continue;
    ++a.grains_in_box;
    a.grain_volume_mm3 += v;
    a.inner_surface_mm2 += a.grain_area_in_box[g];
    const PackGrain& pg = pack.grains[g];
    const double mass = v * scene.grains[pg.kind].density * 1e-3;
    class_mass[class_offset[pg.kind] + pg.fraction] += mass;
    total_mass += mass;
    size_mass.emplace_back(pg.sieve_diameter, mass);
  }
  for (std::size_t c = 0; c < class_mass.size(); ++c)
    a.mass_percent[c].settled_percent = total_mass > 0.0 ? 100.0 * class_mass[c] / total_mass : 0.0;
  a.bound_volume_mm3 = a.inner_surface_mm2 * a.film_thickness_mm;                 // eq. 12
  a.porosity_total = (a.bulk_volume_mm3 - a.grain_volume_mm3) / a.bulk_volume_mm3;  // eq. 10
  a.porosity_effective =
      (a.bulk_volume_mm3 - (a.grain_volume_mm3 + a.bound_volume_mm3)) / a.bulk_volume_mm3;  // eq. 11
  a.sorting = sorting_coefficients(std::move(size_mass));
  return a;
}

}  // namespace s3d

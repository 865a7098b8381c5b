#include "settle3d/analysis.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "box_clip.h"
#include "geometry.h"
#include "kernels/periodic_images.h"
#include "pack_geometry.h"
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

namespace {

// Each grain's volume and surface inside the box (at its periodic images too), per grain in
// parallel, each into its own slot; sums are taken in id order afterwards, so the figures are
// the same bit for bit with any thread count.
void measure_in_box(const Pack& pack, PackAnalysis& a) {
  const Scene& scene = pack.scene;
  const Aabb box = scene_box(scene);
  const std::size_t n = pack.grains.size();
  a.grain_volume_in_box.assign(n, 0.0);
  a.grain_area_in_box.assign(n, 0.0);
  const kern::PeriodicImages images =
      kern::periodic_images(scene.box_size[0], scene.box_size[2], scene.sides == SidesMode::periodic);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<Vec3> verts;
    for (std::size_t g = r.begin(); g != r.end(); ++g) {
      grain_vertices(pack, g, verts);
      double volume = 0.0, area = 0.0;
      // Periodic sides: a grain that crosses a side also lies in the box at its image, so the box
      // is measured against the grain shifted by one box length either way.
      for (int k = 0; k < images.count; ++k) {
        const InsideMeasure m = measure_inside_box(verts, pack.triangles_of(g), box.translated(-images.shift[k]));
        volume += m.volume;
        area += m.area;
      }
      a.grain_volume_in_box[g] = volume;
      a.grain_area_in_box[g] = area;
    }
  });
}

// Mass inside the box per (kind, fraction) class: class_mass[offset[kind] + fraction].
struct ClassMasses {
  std::vector<std::size_t> offset;
  std::vector<double> mass;
  double total = 0.0;
  double of(std::size_t kind, std::size_t fraction) const { return mass[offset[kind] + fraction]; }
};

// Each layer's lowest and highest grain point and highest centre, mm above the box floor.
void layer_extents(const Pack& pack, PackAnalysis& a) {
  const Scene& scene = pack.scene;
  std::vector<bool> layer_seen(a.layers.size(), false);
  for (std::size_t g = 0; g < pack.grains.size(); ++g) {
    const PackGrain& pg = pack.grains[g];
    LayerAnalysis& la = a.layers[pg.layer];
    double lo = pg.cg[1], hi = pg.cg[1];
    const double* v = pack.vertex_data(g);
    for (std::uint32_t i = 0; i < pack.vertex_count(g); ++i) {
      lo = std::min(lo, v[3 * i + 1]);
      hi = std::max(hi, v[3 * i + 1]);
    }
    lo -= scene.box_origin[1];
    hi -= scene.box_origin[1];
    const double centre = pg.cg[1] - scene.box_origin[1];
    if (!layer_seen[pg.layer]) {
      layer_seen[pg.layer] = true;
      la.grains_lowest_mm = lo;
      la.grains_highest_mm = hi;
      la.centres_highest_mm = centre;
    }
    la.grains_lowest_mm = std::min(la.grains_lowest_mm, lo);
    la.grains_highest_mm = std::max(la.grains_highest_mm, hi);
    la.centres_highest_mm = std::max(la.centres_highest_mm, centre);
  }
}

// A layer's slab, mass spectrum against its own target, sorting and (layered scenes) porosity.
void layer_figures(const Pack& pack, const std::vector<Layer>& layers, std::size_t l, const ClassMasses& classes,
                   std::vector<std::pair<double, double>>&& size_mass, LayerAnalysis& la) {
  const Scene& scene = pack.scene;
  const Layer& layer = layers[l];
  la.bottom_mm = l == 0 ? 0.0 : layers[l - 1].top_mm;
  la.top_mm = std::min(layer.top_mm, scene.box_size[1]);
  double layer_mass = 0.0;
  for (std::uint32_t k = layer.first_kind; k < layer.first_kind + layer.kind_count; ++k)
    for (std::size_t f = 0; f < scene.grains[k].fractions.size(); ++f) layer_mass += classes.of(k, f);
  for (std::uint32_t k = layer.first_kind; k < layer.first_kind + layer.kind_count; ++k) {
    const GrainKind& kind = scene.grains[k];
    for (std::size_t f = 0; f < kind.fractions.size(); ++f) {
      const double m = classes.of(k, f);
      la.mass_percent.push_back({kind.type, kind.fractions[f].name, kind.fractions[f].mass_percent,
                                 layer_mass > 0.0 ? 100.0 * m / layer_mass : 0.0});
    }
  }
  la.sorting = sorting_coefficients(std::move(size_mass));
  if (layers.size() > 1) {
    Region slab;
    for (int i = 0; i < 3; ++i) {
      slab.lo[i] = scene.box_origin[i];
      slab.hi[i] = scene.box_origin[i] + scene.box_size[i];
    }
    slab.lo[1] = scene.box_origin[1] + la.bottom_mm;
    slab.hi[1] = scene.box_origin[1] + la.top_mm;
    la.porosity = porosity_in(pack, slab).porosity;
  }
}

// The whole pack's classes: per class for one layer; merged by type and fraction for several.
void pack_mass_percent(const Scene& scene, const ClassMasses& classes, bool layered, PackAnalysis& a) {
  for (std::size_t k = 0; k < scene.grains.size(); ++k) {
    const GrainKind& kind = scene.grains[k];
    for (std::size_t f = 0; f < kind.fractions.size(); ++f) {
      const double percent = classes.total > 0.0 ? 100.0 * classes.of(k, f) / classes.total : 0.0;
      auto same = std::find_if(a.mass_percent.begin(), a.mass_percent.end(), [&](const ClassShare& c) {
        return c.type == kind.type && c.fraction == kind.fractions[f].name;
      });
      if (layered && same != a.mass_percent.end()) {
        same->settled_percent += percent;
      } else {
        a.mass_percent.push_back({kind.type, kind.fractions[f].name, layered ? 0.0 : kind.fractions[f].mass_percent, percent});
      }
    }
  }
}

}  // namespace

PackAnalysis analyze(const Pack& pack) {
  PackAnalysis a;
  const Scene& scene = pack.scene;
  a.bulk_volume_mm3 = scene.box_size[0] * scene.box_size[1] * scene.box_size[2];
  a.grains_settled = pack.grains.size();
  measure_in_box(pack, a);

  // Mass inside the box per (kind, fraction) class and per layer.
  ClassMasses classes;
  std::size_t class_count = 0;
  for (const GrainKind& kind : scene.grains) {
    classes.offset.push_back(class_count);
    class_count += kind.fractions.size();
  }
  classes.mass.assign(class_count, 0.0);
  const std::vector<Layer> layers = layers_of(scene);
  std::vector<std::vector<std::pair<double, double>>> layer_size_mass(layers.size());
  std::vector<std::pair<double, double>> size_mass;
  a.layers.resize(layers.size());
  for (std::size_t g = 0; g < pack.grains.size(); ++g) {
    const double v = a.grain_volume_in_box[g];
    // A grain resting on the top face from above has zero volume inside: it is not in the box.
    if (!(v > 0.0)) continue;
    ++a.grains_in_box;
    a.grain_volume_mm3 += v;
    a.inner_surface_mm2 += a.grain_area_in_box[g];
    const PackGrain& pg = pack.grains[g];
    const double mass = v * scene.grains[pg.kind].density * 1e-3;
    classes.mass[classes.offset[pg.kind] + pg.fraction] += mass;
    classes.total += mass;
    size_mass.emplace_back(pg.sieve_diameter, mass);
    ++a.layers[pg.layer].grains_in_box;
    layer_size_mass[pg.layer].emplace_back(pg.sieve_diameter, mass);
  }
  layer_extents(pack, a);
  for (std::size_t l = 0; l < layers.size(); ++l)
    layer_figures(pack, layers, l, classes, std::move(layer_size_mass[l]), a.layers[l]);
  const bool layered = layers.size() > 1;
  pack_mass_percent(scene, classes, layered, a);
  a.bound_volume_mm3 = a.inner_surface_mm2 * a.film_thickness_mm;                 // eq. 12
  a.porosity_total = (a.bulk_volume_mm3 - a.grain_volume_mm3) / a.bulk_volume_mm3;  // eq. 10
  a.porosity_effective =
      (a.bulk_volume_mm3 - (a.grain_volume_mm3 + a.bound_volume_mm3)) / a.bulk_volume_mm3;  // eq. 11
  a.sorting = sorting_coefficients(std::move(size_mass));
  if (!layered) a.layers[0].porosity = a.porosity_total;
  return a;
}

}  // namespace s3d

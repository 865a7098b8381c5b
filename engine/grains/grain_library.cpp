#include "grain_library.h"

#include <algorithm>
#include <cmath>

#include "kind_shapes.h"

namespace s3d {

namespace {

bool same_topology(const Topology& a, const Topology& b) {
  if (a.vertex_count != b.vertex_count || a.triangles.size() != b.triangles.size()) return false;
  for (std::size_t i = 0; i < a.triangles.size(); ++i)
    if (!std::equal(a.triangles[i].v, a.triangles[i].v + 3, b.triangles[i].v)) return false;
  return true;
}

}  // namespace

GrainLibrary::GrainLibrary(const Scene& scene) {
  smallest_sieve = std::numeric_limits<double>::infinity();
  layer_classes.resize(layers_of(scene).size());
  for (std::uint32_t k = 0; k < scene.grains.size(); ++k) {
    const GrainKind& kind = scene.grains[k];
    Range& own_shapes = kind_shapes.emplace_back();
    own_shapes.first = static_cast<std::uint32_t>(shapes.size());
    // Kinds whose shapes have the same mesh (one refinement level, say) share its topology.
    double unit_volume = 0.0, largest_unit = 0.0;
    for (KindShape& ks : make_kind_shapes(scene, k)) {
      std::size_t t = 0;
      while (t < topologies.size() && !same_topology(topologies[t], ks.topology)) ++t;
      if (t == topologies.size()) topologies.push_back(std::move(ks.topology));
      ks.shape.topology = static_cast<std::uint32_t>(t);
      shapes.push_back(std::move(ks.shape));
      const ShapeTemplate& shape = shapes.back();
      // Volume of the unit template (sieve diameter = intermediate extent) for expected masses,
      // averaged over the kind's shapes (each is drawn equally often).
      const MeshProperties unit = compute_properties(shape.vertices, topologies[shape.topology]);
      unit_volume += unit.volume / std::pow(shape.intermediate_extent, 3);
      largest_unit = std::max(largest_unit, shape.max_diameter / shape.intermediate_extent);
      ++own_shapes.count;
    }
    unit_volume /= own_shapes.count;
    for (std::uint32_t f = 0; f < kind.fractions.size(); ++f) {
      const SizeFraction& fr = kind.fractions[f];
      GrainClass c;
      c.kind = k;
      c.fraction = f;
      c.layer = layer_of_kind(scene, k);
      c.min_mm = fr.min_mm;
      c.max_mm = fr.max_mm;
      c.target_share = fr.mass_percent / 100.0;
      // Sizes are uniform in diameter within a fraction, so E[d^3] = (b^4 - a^4) / (4 (b - a)).
      const double a = fr.min_mm, b = fr.max_mm;
      const double mean_d3 = b > a ? (b * b * b * b - a * a * a * a) / (4.0 * (b - a)) : a * a * a;
      c.mean_mass_g = grain_mass_g(unit_volume * mean_d3, kind.density);
      Range& range = layer_classes[c.layer];
      if (range.count == 0) range.first = static_cast<std::uint32_t>(classes.size());
      ++range.count;
      classes.push_back(c);
      largest_diameter = std::max(largest_diameter, b * largest_unit * (1.0 + kind.morphology.roughness));
      smallest_sieve = std::min(smallest_sieve, a);
    }
  }
}

}  // namespace s3d

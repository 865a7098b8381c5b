#include "grain_library.h"

#include <algorithm>
#include <cmath>

namespace s3d {

GrainLibrary::GrainLibrary(const Scene& scene) {
  // One icosphere per level in use; kinds of one level share its topology.
  std::vector<Icosphere> spheres(kMaxRefinement + 1);
  std::vector<int> topology_of_level(kMaxRefinement + 1, -1);
  smallest_sieve = std::numeric_limits<double>::infinity();
  layer_classes.resize(layers_of(scene).size());
  for (std::uint32_t k = 0; k < scene.grains.size(); ++k) {
    const GrainKind& kind = scene.grains[k];
    const int level = kind_refinement(scene, kind);
    if (topology_of_level.at(level) < 0) {
      spheres[level] = make_icosphere(level);
      topology_of_level[level] = static_cast<int>(topologies.size());
      topologies.push_back(spheres[level].topology);
    }
    shapes.push_back(make_shape_template(spheres[level], kind.morphology));
    shapes.back().topology = static_cast<std::uint32_t>(topology_of_level[level]);
    const ShapeTemplate& shape = shapes.back();
    // Volume of the unit template (sieve diameter = intermediate extent) for expected masses.
    const MeshProperties unit = compute_properties(shape.vertices, topologies[shape.topology]);
    const double unit_volume = unit.volume / std::pow(shape.intermediate_extent, 3);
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
      const double scale = b / shape.intermediate_extent * (1.0 + kind.morphology.roughness);
      largest_diameter = std::max(largest_diameter, scale * shape.max_diameter);
      smallest_sieve = std::min(smallest_sieve, a);
    }
  }
}

}  // namespace s3d

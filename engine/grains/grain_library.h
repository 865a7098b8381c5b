// What a scene's grains are made of, built once per run: the topologies its grains have (one per
// refinement level in use), one shape template per grain kind, and the table of (kind, fraction)
// classes with their target mass shares. The grain stream draws from it; the scene loader checks
// against it.
#pragma once

#include <vector>

#include "icosphere.h"
#include "morphology.h"
#include "settle3d/scene.h"

namespace s3d {

struct GrainClass {
  std::uint32_t kind = 0;      // index into Scene::grains
  std::uint32_t fraction = 0;  // index into that kind's fractions
  double min_mm = 0.0, max_mm = 0.0;
  std::uint32_t layer = 0;     // the layer its kind belongs to
  double target_share = 0.0;   // of the layer's total mass, 0..1
  double mean_mass_g = 0.0;    // expected mass of one grain of this class
};

struct GrainLibrary {
  std::vector<Topology> topologies;   // in order of first use by the kinds; shapes name one
  std::vector<ShapeTemplate> shapes;  // every kind's templates, kind after kind (kind_shapes)
  std::vector<GrainClass> classes;  // layer after layer (kinds are)
  struct Range {
    std::uint32_t first = 0, count = 0;
  };
  std::vector<Range> layer_classes;  // per layer: its classes
  std::vector<Range> kind_shapes;    // per kind: its templates in shapes (a grain draws one)
  double largest_diameter = 0.0;         // mm
  double smallest_sieve = 0.0;           // mm

  explicit GrainLibrary(const Scene& scene);
};

// mm3 x g/cm3 -> g
inline double grain_mass_g(double volume_mm3, double density) { return volume_mm3 * density * 1e-3; }

}  // namespace s3d

#include "grain_stream.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "geometry.h"
#include "rng.h"

namespace s3d {

Eigen::Quaterniond uniform_rotation(double u1, double u2, double u3) {
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  const double t2 = 2.0 * std::numbers::pi * u2, t3 = 2.0 * std::numbers::pi * u3;
  // Eigen's constructor order is (w, x, y, z).
  return Eigen::Quaterniond(b * std::cos(t3), a * std::sin(t2), a * std::cos(t2), b * std::sin(t3));
}

GrainStream::GrainStream(const Scene& scene, const GrainLibrary& library, std::uint32_t layer,
                         std::uint64_t first_index)
    : scene_(scene),
      library_(library),
      classes_(library.layer_classes.at(layer)),
      first_index_(first_index),
      generated_(first_index),
      class_mass_(library.classes.size(), 0.0) {}

std::uint32_t GrainStream::choose_class() const {
  std::uint32_t best = classes_.first;
  double best_deficit = -std::numeric_limits<double>::infinity();
  for (std::uint32_t c = classes_.first; c < classes_.first + classes_.count; ++c) {
    const GrainClass& gc = library_.classes[c];
    const double deficit = (gc.target_share * total_mass_ - class_mass_[c]) / gc.mean_mass_g;
    // Ties (the very first grain, or equal deficits) go to the larger target share, then the
    // lower class index: strictly greater keeps the first of equals.
    if (deficit > best_deficit ||
        (deficit == best_deficit && gc.target_share > library_.classes[best].target_share)) {
      best = c;
      best_deficit = deficit;
    }
  }
  return best;
}

GrainSpec GrainStream::next() {
  GrainSpec spec;
  spec.index = generated_;
  spec.class_id = choose_class();
  const GrainClass& gc = library_.classes[spec.class_id];
  spec.kind = gc.kind;
  spec.fraction = gc.fraction;
  const GrainKind& kind = scene_.grains[gc.kind];

  // Fixed draw order within the grain's own stream: size, orientation, position, shape (only
  // for kinds with several), roughness.
  Rng rng(scene_.seed, spec.index);
  const double diameter = rng.uniform(gc.min_mm, gc.max_mm);
  const double u1 = rng.uniform01(), u2 = rng.uniform01(), u3 = rng.uniform01();
  const double ux = rng.uniform01(), uz = rng.uniform01();
  // A kind with several shapes (a file of shapes, sand grain variants) draws one; a kind with
  // one draws nothing, so the streams of such kinds are what they were before shapes existed.
  const GrainLibrary::Range variants = library_.kind_shapes[gc.kind];
  std::uint32_t variant = 0;
  if (variants.count > 1)
    variant = std::min(variants.count - 1, static_cast<std::uint32_t>(rng.uniform01() * variants.count));
  const ShapeTemplate& shape = library_.shapes[variants.first + variant];
  spec.prototype = make_prototype(shape, library_.topologies[shape.topology], kind.morphology,
                                  diameter, rng);
  spec.orientation = uniform_rotation(u1, u2, u3);

  // Horizontal extent of the posed grain around its CG, so that it starts inside the side walls.
  const Rotation rot = Rotation::from_quaternion(spec.orientation);
  Aabb posed;
  for (const Vec3& v : spec.prototype.vertices) posed.grow(rot.apply(v));
  const double x0 = scene_.box_origin[0], z0 = scene_.box_origin[2];
  const double sx = scene_.box_size[0], sz = scene_.box_size[2];
  if (scene_.sides == SidesMode::periodic) {
    spec.x = x0 + ux * sx;
    spec.z = z0 + uz * sz;
  } else {
    // The scene loader guarantees the grain fits; max() guards the rounding at equality.
    spec.x = x0 - posed.lo.x + ux * std::max(0.0, sx - (posed.hi.x - posed.lo.x));
    spec.z = z0 - posed.lo.z + uz * std::max(0.0, sz - (posed.hi.z - posed.lo.z));
  }
  spec.mass_g = grain_mass_g(spec.prototype.properties.volume, kind.density);

  class_mass_[spec.class_id] += spec.mass_g;
  total_mass_ += spec.mass_g;
  ++generated_;
  return spec;
}

}  // namespace s3d

// Scene helpers that need no scene file: the layers of a scene and the names of its modes.
#include "settle3d/scene.h"

namespace s3d {

std::vector<Layer> layers_of(const Scene& scene) {
  if (!scene.layers.empty()) return scene.layers;
  Layer all;
  all.top_mm = scene.box_size[1];
  all.rotation = scene.rotation;
  all.sliding = scene.sliding;
  all.friction_angle_deg = scene.friction_angle_deg;
  all.full_after = scene.full_after;
  all.kind_count = static_cast<std::uint32_t>(scene.grains.size());
  return {all};
}

Processes processes_of(const Scene& scene, const Layer& layer) {
  return {.rotation = layer.rotation,
          .sliding = layer.sliding,
          .friction_angle_deg = layer.friction_angle_deg,
          .max_steps = scene.max_steps,
          .floor = scene.floor,
          .sides = scene.sides};
}

std::uint32_t layer_of_kind(const Scene& scene, std::uint32_t kind) {
  for (std::uint32_t l = 0; l < scene.layers.size(); ++l)
    if (kind >= scene.layers[l].first_kind && kind - scene.layers[l].first_kind < scene.layers[l].kind_count) return l;
  return 0;
}

const char* sides_mode_name(SidesMode m) {
  switch (m) {
    case SidesMode::stop: return "stop";
    case SidesMode::wall: return "wall";
    case SidesMode::periodic: return "periodic";
  }
  return "?";
}

const char* floor_mode_name(FloorMode m) { return m == FloorMode::support ? "support" : "stop"; }

const char* shape_source_name(ShapeSource s) {
  switch (s) {
    case ShapeSource::icosphere: return "icosphere";
    case ShapeSource::ellipsoid: return "ellipsoid";
    case ShapeSource::superellipsoid: return "superellipsoid";
    case ShapeSource::sand_grain: return "sand_grain";
    case ShapeSource::file: return "file";
  }
  return "?";
}

}  // namespace s3d

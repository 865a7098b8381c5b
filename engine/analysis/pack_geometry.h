// Reading a Pack's geometry for the analyses: a grain's vertices, the box, and the periodic
// images a grain may fill the box with.
#pragma once

#include <vector>

#include "geometry.h"
#include "kernels/periodic_images.h"
#include "scene_box.h"
#include "settle3d/pack.h"

namespace s3d {

inline void grain_vertices(const Pack& pack, std::size_t g, std::vector<Vec3>& out) {
  out.resize(pack.vertex_count(g));
  const double* v = pack.vertex_data(g);
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = {v[3 * i], v[3 * i + 1], v[3 * i + 2]};
}

inline Aabb pack_box(const Scene& scene) { return scene_box(scene); }

// Shifts under which a stored grain also lies in the box: with periodic sides one box length
// either way in x and z (a grain is stored at the image whose CG is inside), else none.
inline std::vector<Vec3> image_shifts(const Scene& scene) {
  const kern::PeriodicImages images =
      kern::periodic_images(scene.box_size[0], scene.box_size[2], scene.sides == SidesMode::periodic);
  return {images.shift, images.shift + images.count};
}

}  // namespace s3d

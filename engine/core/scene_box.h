// The box a scene settles in: origin + [0, size] (docs/scenes.md). The one place that turns
// the scene's numbers into a box, for the pathway's boundaries, the run loop and the analyses.
#pragma once

#include "geometry.h"
#include "settle3d/scene.h"

namespace s3d {

inline Vec3 scene_origin(const Scene& scene) { return {scene.box_origin[0], scene.box_origin[1], scene.box_origin[2]}; }
inline Vec3 scene_size(const Scene& scene) { return {scene.box_size[0], scene.box_size[1], scene.box_size[2]}; }
inline Aabb scene_box(const Scene& scene) { return {scene_origin(scene), scene_origin(scene) + scene_size(scene)}; }

}  // namespace s3d

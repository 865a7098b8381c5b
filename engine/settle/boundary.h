// The box a scene settles in, with its boundary modes: what the floor and the side walls do
// (scene [boundaries]). Shared by the pathway's stages.
#pragma once

#include "geometry.h"
#include "scene_box.h"
#include "settle3d/scene.h"

namespace s3d {

struct Boundary {
  Aabb box;  // origin + [0, size]
  FloorMode floor = FloorMode::support;
  SidesMode sides = SidesMode::stop;

  static Boundary of(const Scene& scene) {
    Boundary b;
    b.box = scene_box(scene);
    b.floor = scene.floor;
    b.sides = scene.sides;
    return b;
  }
  bool periodic() const { return sides == SidesMode::periodic; }
  bool has_walls() const { return sides != SidesMode::periodic; }
  double floor_y() const { return box.lo.y; }

  // Side wall k (0: x = lo.x, 1: x = hi.x, 2: z = lo.z, 3: z = hi.z) as the plane n . x = c with
  // n pointing into the box.
  Vec3 wall_normal(int k) const {
    switch (k) {
      case 0: return {1, 0, 0};
      case 1: return {-1, 0, 0};
      case 2: return {0, 0, 1};
      default: return {0, 0, -1};
    }
  }
  double wall_offset(int k) const {
    switch (k) {
      case 0: return box.lo.x;
      case 1: return -box.hi.x;
      case 2: return box.lo.z;
      default: return -box.hi.z;
    }
  }
};

}  // namespace s3d

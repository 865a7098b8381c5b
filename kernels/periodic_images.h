// Periodic sides (x and z): the shifts under which a grain near a side is also seen at its
// image one box length over, in the one order every user takes them (x shift outer, z inner, from
// -1 to +1). Without periodic sides there is one image, the grain itself.
#pragma once

#include "kernels/vec3.h"

namespace s3d::kern {

struct PeriodicImages {
  int count = 1;
  Vec3 shift[9] = {};
};

inline PeriodicImages periodic_images(double size_x, double size_z, bool periodic) {
  PeriodicImages images;
  if (!periodic) return images;
  images.count = 0;
  for (int di = -1; di <= 1; ++di)
    for (int dk = -1; dk <= 1; ++dk) images.shift[images.count++] = {di * size_x, 0.0, dk * size_z};
  return images;
}

}  // namespace s3d::kern

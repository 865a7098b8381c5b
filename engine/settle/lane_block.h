// Fixed-width blocks of gathered feature pairs, one column per coordinate, for the batched
// kernels (kernels/rotation_batch.h). The rotation sweep fills a block pair by pair while it
// walks the settled triangles, and evaluates it when it is full or when a settled grain is done;
// a partial block is padded with inert lanes (zeros: a point on the axis, a feature of zero size,
// which the kernels' filter pass rejects) up to a multiple of kLaneGroup, so the evaluation loops
// run over whole groups and need no lane tests.
#pragma once

#include <cstddef>
#include <cstdint>

#include "kernels/vec3.h"

namespace s3d {

inline constexpr std::size_t kLaneGroup = 8;  // a multiple of every SIMD width in use (2, 4, 8)

template <std::size_t Columns>
struct LaneBlock {
  static constexpr std::size_t kCapacity = 64;
  static_assert(kCapacity % kLaneGroup == 0);

  alignas(64) double column[Columns][kCapacity];
  double keep[kCapacity];  // scratch of the kernels' filter pass
  std::size_t size = 0;

  bool full() const { return size == kCapacity; }
  bool empty() const { return size == 0; }

  // Appends one lane from consecutive Vec3 values (Columns / 3 of them).
  template <class... V>
  void push(const V&... points) {
    static_assert(sizeof...(V) * 3 == Columns);
    std::size_t c = 0;
    ((column[c++][size] = points.x, column[c++][size] = points.y, column[c++][size] = points.z), ...);
    ++size;
  }

  // Pads the block with inert lanes up to a multiple of kLaneGroup; returns that lane count.
  std::size_t padded() {
    const std::size_t n = (size + kLaneGroup - 1) / kLaneGroup * kLaneGroup;
    for (std::size_t c = 0; c < Columns; ++c)
      for (std::size_t i = size; i < n; ++i) column[c][i] = 0.0;
    return n;
  }
};

}  // namespace s3d

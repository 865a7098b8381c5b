#include "settled_store.h"

#include <algorithm>
#include <cassert>

namespace s3d {

SettledStore::SettledStore(const Topology& topology, std::uint64_t capacity) : topology_(topology) {
  triangles_ = static_cast<std::uint32_t>(topology_.triangles.size());
  const std::uint32_t f = triangles_;
  triangles_per_patch_ = 1;
  while (triangles_per_patch_ < 16 && f % (triangles_per_patch_ * 4) == 0 &&
         f / (triangles_per_patch_ * 4) >= 20)
    triangles_per_patch_ *= 4;
  patches_per_grain_ = f / triangles_per_patch_;

  // Blocks of about 1 MiB (a power of two grains, 1 to 4096).
  const std::size_t bytes_per_grain = sizeof(SettledGrain) + 3 * sizeof(double) * (topology_.vertex_count + f) +
                                      (sizeof(Aabb) + sizeof(double)) * patches_per_grain_;
  shift_ = 0;
  while (shift_ < 12 && (std::size_t(2) << shift_) * bytes_per_grain <= (std::size_t(1) << 20)) ++shift_;
  mask_ = (1u << shift_) - 1;
  const std::size_t per_block = std::size_t(1) << shift_;
  // Ids are 32 bits, and no machine holds more than 64 GiB of grains: the directory of blocks is
  // sized for the capacity within those limits (a few pointers per block).
  const std::uint64_t memory_limit = (std::uint64_t(64) << 30) / bytes_per_grain;
  const std::size_t grains = std::max<std::uint64_t>(1, std::min({capacity, memory_limit, std::uint64_t(0xFFFFFFFEull)}));
  capacity_ = grains;
  records_ = AppendOnlyArray<SettledGrain>(per_block, grains);
  for (auto* v : {&vx_, &vy_, &vz_})
    *v = AppendOnlyArray<double>(per_block * topology_.vertex_count, grains * topology_.vertex_count);
  for (auto* v : {&nx_, &ny_, &nz_}) *v = AppendOnlyArray<double>(per_block * f, grains * f);
  patch_bounds_ = AppendOnlyArray<Aabb>(per_block * patches_per_grain_, grains * patches_per_grain_);
  patch_max_ny_ = AppendOnlyArray<double>(per_block * patches_per_grain_, grains * patches_per_grain_);
}

std::uint32_t SettledStore::add(const SettledGrain& grain, std::span<const Vec3> world_vertices) {
  assert(world_vertices.size() == topology_.vertex_count);
  const std::uint32_t id = size_.load(std::memory_order_relaxed);
  *records_.append(1) = grain;
  const std::size_t v = topology_.vertex_count;
  double *x = vx_.append(v), *y = vy_.append(v), *z = vz_.append(v);
  double top = top_.load(std::memory_order_relaxed);
  for (std::size_t i = 0; i < v; ++i) {
    x[i] = world_vertices[i].x;
    y[i] = world_vertices[i].y;
    z[i] = world_vertices[i].z;
    top = std::max(top, world_vertices[i].y);
  }
  double *nx = nx_.append(triangles_), *ny = ny_.append(triangles_), *nz = nz_.append(triangles_);
  Aabb* boxes = patch_bounds_.append(patches_per_grain_);
  double* max_ny = patch_max_ny_.append(patches_per_grain_);
  for (std::uint32_t p = 0; p < patches_per_grain_; ++p) {
    Aabb box;
    double patch_ny = -1.0;
    for (std::uint32_t t = p * triangles_per_patch_; t < (p + 1) * triangles_per_patch_; ++t) {
      const Triangle& tri = topology_.triangles[t];
      const Vec3 n = triangle_normal(world_vertices, tri);
      nx[t] = n.x;
      ny[t] = n.y;
      nz[t] = n.z;
      patch_ny = std::max(patch_ny, n.y);
      for (std::uint32_t k : tri.v) box.grow(world_vertices[k]);
    }
    boxes[p] = box;
    max_ny[p] = patch_ny;
  }
  top_.store(top, std::memory_order_relaxed);
  largest_radius_.store(std::max(largest_radius_.load(std::memory_order_relaxed), grain.bounding_radius),
                        std::memory_order_relaxed);
  size_.store(id + 1, std::memory_order_release);
  return id;
}

}  // namespace s3d

#include "settled_store.h"

#include <cassert>

namespace s3d {

SettledStore::SettledStore(const Topology& topology) : topology_(topology) {
  const auto f = static_cast<std::uint32_t>(topology_.triangles.size());
  triangles_per_patch_ = 1;
  while (triangles_per_patch_ < 16 && f % (triangles_per_patch_ * 4) == 0 &&
         f / (triangles_per_patch_ * 4) >= 20)
    triangles_per_patch_ *= 4;
  patches_per_grain_ = f / triangles_per_patch_;
}

std::uint32_t SettledStore::add(const SettledGrain& grain, std::span<const Vec3> world_vertices) {
  assert(world_vertices.size() == topology_.vertex_count);
  const auto id = static_cast<std::uint32_t>(grains_.size());
  grains_.push_back(grain);
  for (const Vec3& v : world_vertices) {
    vx_.push_back(v.x);
    vy_.push_back(v.y);
    vz_.push_back(v.z);
    top_ = std::max(top_, v.y);
  }
  for (std::uint32_t p = 0; p < patches_per_grain_; ++p) {
    Aabb box;
    double max_ny = -1.0;
    for (std::uint32_t t = p * triangles_per_patch_; t < (p + 1) * triangles_per_patch_; ++t) {
      const Triangle& tri = topology_.triangles[t];
      const Vec3 n = triangle_normal(world_vertices, tri);
      nx_.push_back(n.x);
      ny_.push_back(n.y);
      nz_.push_back(n.z);
      max_ny = std::max(max_ny, n.y);
      for (std::uint32_t k : tri.v) box.grow(world_vertices[k]);
    }
    patch_bounds_.push_back(box);
    patch_max_ny_.push_back(max_ny);
  }
  largest_radius_ = std::max(largest_radius_, grain.bounding_radius);
  return id;
}

void SettledStore::copy_vertices(std::uint32_t grain, std::vector<Vec3>& out) const {
  out.resize(vertices_per_grain());
  const std::size_t base = std::size_t(grain) * vertices_per_grain();
  for (std::uint32_t i = 0; i < vertices_per_grain(); ++i)
    out[i] = {vx_[base + i], vy_[base + i], vz_[base + i]};
}

}  // namespace s3d

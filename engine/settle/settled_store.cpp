#include "settled_store.h"

#include <algorithm>
#include <cassert>

namespace s3d {

std::uint32_t triangles_per_patch(std::size_t triangles) {
  std::uint32_t per = 1;
  while (per < 16 && triangles >= std::size_t{20} * per * 4) per *= 4;
  return per;
}

SettledStore::SettledStore(const std::vector<Topology>& topologies, std::uint64_t capacity) {
  std::size_t most_vertices = 1, most_triangles = 1, most_patches = 1, bytes_per_grain = sizeof(SettledGrain);
  for (const Topology& t : topologies) {
    StoreTopology st{t, 1, 0};
    const auto f = static_cast<std::uint32_t>(t.triangles.size());
    st.triangles_per_patch = triangles_per_patch(f);
    st.patches = (f + st.triangles_per_patch - 1) / st.triangles_per_patch;
    topologies_.push_back(std::move(st));
    most_vertices = std::max<std::size_t>(most_vertices, t.vertex_count);
    most_triangles = std::max<std::size_t>(most_triangles, f);
    most_patches = std::max<std::size_t>(most_patches, topologies_.back().patches);
    max_vertices_ = std::max(max_vertices_, t.vertex_count);
    max_edges_ = std::max(max_edges_, static_cast<std::uint32_t>(t.edges.size()));
  }
  bytes_per_grain = std::max(bytes_per_grain, sizeof(SettledGrain) + sizeof(Slot) +
                                                  3 * sizeof(double) * (most_vertices + most_triangles) +
                                                  (sizeof(Aabb) + sizeof(double)) * most_patches);
  // Ids are 32 bits, and no machine holds more than 64 GiB of grains: the directories of blocks
  // are sized for the capacity within those limits (a few pointers per block).
  const std::uint64_t memory_limit = (std::uint64_t(64) << 30) / bytes_per_grain;
  const std::size_t grains = std::max<std::uint64_t>(1, std::min({capacity, memory_limit, std::uint64_t(0xFFFFFFFEull)}));
  capacity_ = grains;
  // Blocks of about 1 MiB each (at least one grain's run).
  auto block_of = [](std::size_t element_bytes) { return (std::size_t(1) << 20) / element_bytes; };
  records_ = AppendOnlyArray<SettledGrain>(block_of(sizeof(SettledGrain)), grains);
  slots_ = AppendOnlyArray<Slot>(block_of(sizeof(Slot)), grains);
  for (auto* v : {&vx_, &vy_, &vz_})
    *v = AppendOnlyArray<double>(block_of(sizeof(double)), grains * most_vertices, most_vertices);
  for (auto* v : {&nx_, &ny_, &nz_})
    *v = AppendOnlyArray<double>(block_of(sizeof(double)), grains * most_triangles, most_triangles);
  // Arrays indexed by one slot index must have blocks of the same length in elements, so that
  // they skip to the next block at the same runs (a run that does not fit starts a new block):
  // the patch boxes set it for the patches' n_y too.
  patch_bounds_ = AppendOnlyArray<Aabb>(block_of(sizeof(Aabb)), grains * most_patches, most_patches);
  patch_max_ny_ = AppendOnlyArray<double>(block_of(sizeof(Aabb)), grains * most_patches, most_patches);
}

std::uint32_t SettledStore::add(const SettledGrain& grain, std::uint32_t topology,
                                std::span<const Vec3> world_vertices) {
  const StoreTopology& st = topologies_.at(topology);
  const Topology& mesh = st.mesh;
  assert(world_vertices.size() == mesh.vertex_count);
  const std::uint32_t id = size_.load(std::memory_order_relaxed);
  *records_.at_mut(records_.append(1)) = grain;
  Slot slot;
  slot.topology = topology;
  const std::size_t v = mesh.vertex_count, f = mesh.triangles.size();
  slot.vertex = vx_.append(v);
  [[maybe_unused]] const std::size_t y_index = vy_.append(v), z_index = vz_.append(v);
  assert(y_index == slot.vertex && z_index == slot.vertex);
  double *x = vx_.at_mut(slot.vertex), *y = vy_.at_mut(slot.vertex), *z = vz_.at_mut(slot.vertex);
  double top = top_.load(std::memory_order_relaxed);
  for (std::size_t i = 0; i < v; ++i) {
    x[i] = world_vertices[i].x;
    y[i] = world_vertices[i].y;
    z[i] = world_vertices[i].z;
    top = std::max(top, world_vertices[i].y);
  }
  // The three coordinate arrays (and the three normal arrays, and the two patch arrays) have the
  // same block length and grow in step, so one index serves each group.
  slot.triangle = nx_.append(f);
  [[maybe_unused]] const std::size_t ny_run = ny_.append(f), nz_run = nz_.append(f);
  assert(ny_run == slot.triangle && nz_run == slot.triangle);
  slot.patch = patch_bounds_.append(st.patches);
  [[maybe_unused]] const std::size_t ny_index = patch_max_ny_.append(st.patches);
  assert(ny_index == slot.patch);
  double *nx = nx_.at_mut(slot.triangle), *ny = ny_.at_mut(slot.triangle), *nz = nz_.at_mut(slot.triangle);
  Aabb* boxes = patch_bounds_.at_mut(slot.patch);
  double* max_ny = patch_max_ny_.at_mut(slot.patch);
  for (std::uint32_t p = 0; p < st.patches; ++p) {
    Aabb box;
    double patch_ny = -1.0;
    const std::size_t end = std::min<std::size_t>(f, std::size_t{p + 1} * st.triangles_per_patch);
    for (std::size_t t = std::size_t{p} * st.triangles_per_patch; t < end; ++t) {
      const Triangle& tri = mesh.triangles[t];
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
  *slots_.at_mut(slots_.append(1)) = slot;
  top_.store(top, std::memory_order_relaxed);
  largest_radius_.store(std::max(largest_radius_.load(std::memory_order_relaxed), grain.bounding_radius),
                        std::memory_order_relaxed);
  size_.store(id + 1, std::memory_order_release);
  return id;
}

}  // namespace s3d

#include "finite_volume_grid.h"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "kernels/periodic_images.h"

namespace s3d {

FiniteVolumeGrid::FiniteVolumeGrid(Vec3 origin, Vec3 size, double height, double cell_size,
                                   bool periodic, std::uint64_t capacity)
    : origin_(origin), size_(size), cell_(cell_size), periodic_(periodic) {
  auto count = [&](double extent) {
    return std::clamp(static_cast<int>(std::ceil(extent / cell_)), 1, 4096);
  };
  nx_ = count(size.x);
  ny_ = count(height);
  nz_ = count(size.z);
  const std::size_t cells = std::size_t(nx_) * ny_ * nz_;
  head_ = std::make_unique<std::atomic<std::uint32_t>[]>(cells);
  for (std::size_t c = 0; c < cells; ++c) head_[c].store(kEnd, std::memory_order_relaxed);
  next_ = AppendOnlyArray<std::uint32_t>(4096, std::max<std::uint64_t>(1, capacity));
}

int FiniteVolumeGrid::cell_index(double v, double lo, int n) const {
  const double c = std::floor((v - lo) / cell_);
  return static_cast<int>(std::clamp(c, 0.0, double(n - 1)));
}

void FiniteVolumeGrid::insert(std::uint32_t id, Vec3 cg) {
  assert(id == inserted_);  // the links are indexed by id
  ++inserted_;
  const int i = cell_index(cg.x, origin_.x, nx_);
  const int j = cell_index(cg.y, origin_.y, ny_);
  const int k = cell_index(cg.z, origin_.z, nz_);
  std::atomic<std::uint32_t>& head = head_[(std::size_t(j) * nz_ + k) * nx_ + i];
  *next_.at_mut(next_.append(1)) = head.load(std::memory_order_relaxed);
  head.store(id, std::memory_order_release);
}

void FiniteVolumeGrid::query_image(const Aabb& q, Vec3 offset, const SettledStore& store,
                                   std::vector<CandidateGrain>& out, std::uint32_t limit) const {
  // A grain reaches at most its bounding radius from its CG, so cells within that reach of the
  // query box can hold a grain that meets it. Cells are clamped: the edge cells also hold grains
  // whose CG lies beyond the grid (above the box top, or outside the sides in "stop" mode).
  const Aabb local = q.translated(-offset);
  const Aabb reach = local.expanded(store.largest_radius());
  const int i0 = cell_index(reach.lo.x, origin_.x, nx_), i1 = cell_index(reach.hi.x, origin_.x, nx_);
  const int j0 = cell_index(reach.lo.y, origin_.y, ny_), j1 = cell_index(reach.hi.y, origin_.y, ny_);
  const int k0 = cell_index(reach.lo.z, origin_.z, nz_), k1 = cell_index(reach.hi.z, origin_.z, nz_);
  for (int j = j0; j <= j1; ++j)
    for (int k = k0; k <= k1; ++k)
      for (int i = i0; i <= i1; ++i)
        for (std::uint32_t id = head_[(std::size_t(j) * nz_ + k) * nx_ + i].load(std::memory_order_acquire);
             id != kEnd; id = *next_.at(id))
          if (id < limit && store.grain(id).bounds.overlaps(local)) out.push_back({id, offset});
}

void FiniteVolumeGrid::query(const Aabb& q, const SettledStore& store, std::vector<CandidateGrain>& out,
                             std::uint32_t limit) const {
  const std::size_t first = out.size();
  if (!periodic_) {
    query_image(q, {}, store, out, limit);
  } else {
    // Images one box length over in x and z; only those whose box can meet q are searched.
    const double r = store.largest_radius();
    const kern::PeriodicImages images = kern::periodic_images(size_.x, size_.z, true);
    for (int k = 0; k < images.count; ++k) {
      const Vec3 offset = images.shift[k];
      const Aabb local = q.translated(-offset).expanded(r);
      if (local.hi.x < origin_.x - r || local.lo.x > origin_.x + size_.x + r) continue;
      if (local.hi.z < origin_.z - r || local.lo.z > origin_.z + size_.z + r) continue;
      query_image(q, offset, store, out, limit);
    }
  }
  std::sort(out.begin() + first, out.end(), [](const CandidateGrain& a, const CandidateGrain& b) {
    if (a.id != b.id) return a.id < b.id;
    if (a.offset.x != b.offset.x) return a.offset.x < b.offset.x;
    return a.offset.z < b.offset.z;
  });
}

}  // namespace s3d

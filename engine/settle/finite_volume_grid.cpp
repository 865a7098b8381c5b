#include "finite_volume_grid.h"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "kernels/periodic_images.h"

namespace s3d {

namespace {

// A finer level is not worth more cells than this (4 bytes each).
constexpr std::size_t kMaxCellsPerLevel = std::size_t(1) << 24;

// Margin on a grain's bounding radius (relative to it) when its level is chosen: its vertices,
// rounded about the CG, may reach a little beyond the radius and must stay within the cell reach.
constexpr double kLevelFitSlackRel = 1e-6;

}  // namespace

FiniteVolumeGrid::FiniteVolumeGrid(Vec3 origin, Vec3 size, double height, double cell_size,
                                   bool periodic, std::uint64_t capacity, double finest_cell)
    : origin_(origin), size_(size), periodic_(periodic) {
  auto add_level = [&](double cell) {
    auto count = [&](double extent) { return std::clamp(static_cast<int>(std::ceil(extent / cell)), 1, 4096); };
    Level level;
    level.cell = cell;
    level.reach = 0.5 * cell;
    level.nx = count(size.x);
    level.ny = count(height);
    level.nz = count(size.z);
    const std::size_t cells = std::size_t(level.nx) * level.ny * level.nz;
    if (!levels_.empty() && cells > kMaxCellsPerLevel) return false;
    level.head = std::make_unique<std::atomic<std::uint32_t>[]>(cells);
    for (std::size_t c = 0; c < cells; ++c) level.head[c].store(kEnd, std::memory_order_relaxed);
    levels_.push_back(std::move(level));
    return true;
  };
  add_level(cell_size);
  for (double cell = 0.25 * cell_size; finest_cell > 0.0 && cell >= finest_cell; cell *= 0.25)
    if (!add_level(cell)) break;
  next_ = AppendOnlyArray<std::uint32_t>(4096, std::max<std::uint64_t>(1, capacity));
}

int FiniteVolumeGrid::cell_index(double v, double lo, double cell, int n) {
  const double c = std::floor((v - lo) / cell);
  return static_cast<int>(std::clamp(c, 0.0, double(n - 1)));
}

void FiniteVolumeGrid::insert(std::uint32_t id, Vec3 cg, double bounding_radius) {
  assert(id == inserted_);  // the links are indexed by id
  ++inserted_;
  // The finest level whose cells the grain fits, with a margin for the rounding of its vertices
  // about the CG; level 0 takes any grain.
  std::size_t k = levels_.size() - 1;
  while (k > 0 && bounding_radius * (1.0 + kLevelFitSlackRel) > levels_[k].reach) --k;
  Level& level = levels_[k];
  const int i = cell_index(cg.x, origin_.x, level.cell, level.nx);
  const int j = cell_index(cg.y, origin_.y, level.cell, level.ny);
  const int l = cell_index(cg.z, origin_.z, level.cell, level.nz);
  std::atomic<std::uint32_t>& head = level.head[(std::size_t(j) * level.nz + l) * level.nx + i];
  *next_.at_mut(next_.append(1)) = head.load(std::memory_order_relaxed);
  head.store(id, std::memory_order_release);
}

void FiniteVolumeGrid::query_image(const Aabb& q, Vec3 offset, const SettledStore& store,
                                   std::vector<CandidateGrain>& out, std::uint32_t limit) const {
  // A grain reaches at most its bounding radius from its CG, so cells within that reach of the
  // query box can hold a grain that meets it: the level's bound, or for level 0 (which takes the
  // grains too large for any finer one) the largest grain's. Cells are clamped: the edge cells
  // also hold grains whose CG lies beyond the grid (above the box top, or outside the sides in
  // "stop" mode).
  const Aabb local = q.translated(-offset);
  for (std::size_t k = 0; k < levels_.size(); ++k) {
    const Level& level = levels_[k];
    const Aabb reach = local.expanded(k == 0 ? store.largest_radius() : level.reach);
    const int i0 = cell_index(reach.lo.x, origin_.x, level.cell, level.nx);
    const int i1 = cell_index(reach.hi.x, origin_.x, level.cell, level.nx);
    const int j0 = cell_index(reach.lo.y, origin_.y, level.cell, level.ny);
    const int j1 = cell_index(reach.hi.y, origin_.y, level.cell, level.ny);
    const int k0 = cell_index(reach.lo.z, origin_.z, level.cell, level.nz);
    const int k1 = cell_index(reach.hi.z, origin_.z, level.cell, level.nz);
    for (int j = j0; j <= j1; ++j)
      for (int l = k0; l <= k1; ++l)
        for (int i = i0; i <= i1; ++i)
          for (std::uint32_t id = level.head[(std::size_t(j) * level.nz + l) * level.nx + i].load(std::memory_order_acquire);
               id != kEnd; id = *next_.at(id))
            if (id < limit && store.grain(id).bounds.overlaps(local)) out.push_back({id, offset});
  }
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

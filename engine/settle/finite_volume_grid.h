// Uniform grid of cubic finite volumes (paper sections 5 and 8.1). Each cell lists the settled
// grains whose centre of gravity lies inside it; a query returns the grains whose bounding box
// meets a query box, coarse to fine: cells within reach of the box, then each grain's box.
//
// Size levels: in a widely graded pack (0.02-0.63 mm silt) cells one largest grain across hold
// hundreds of the smallest grains, and a small grain's query looked at all of them. So there
// are several grids over the same box, cells 1, 1/4, 1/16, ... of the coarsest, down to the
// smallest grain's size; a grain goes into the finest level whose cells are at least its
// bounding diameter, and a query looks into each level's cells within that level's largest
// radius of its box. The grains found are the same as with one level: only fewer are looked at.
//
// Periodic sides: a grain near a side is also seen at its image one box length over. A query
// returns (grain, offset) pairs; the caller adds the offset to the grain's stored coordinates.
// Grains are stored once, at the position where they settled.
//
// Concurrency, as the settled store: one thread inserts (grain ids in ascending order) while
// workers query for the grains below their snapshot. A cell is a list threaded through the grains,
// newest first: its head is an atomic id, published after the grain's link is written, and a
// query skips the ids at or above its limit.
#pragma once

#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "append_only_array.h"
#include "geometry.h"
#include "settled_store.h"

namespace s3d {

struct CandidateGrain {
  std::uint32_t id = 0;
  Vec3 offset{};  // periodic image shift (zero without periodic sides)
};
static_assert(sizeof(CandidateGrain) == 32);  // id padded to 8, then the shift

// "Every grain": the limit of a query that sees the whole store.
inline constexpr std::uint32_t kAllGrains = std::numeric_limits<std::uint32_t>::max();

class FiniteVolumeGrid {
 public:
  // Covers the box's x and z; in y from the floor up to `height` (cells above collect the rest).
  // capacity: the most grains it will hold. Levels of cells cell_size / 4^k for k >= 1 are added
  // while they are at least finest_cell (the smallest grain's diameter; 0: one level).
  FiniteVolumeGrid(Vec3 origin, Vec3 size, double height, double cell_size, bool periodic,
                   std::uint64_t capacity, double finest_cell = 0.0);

  // Grains are inserted in id order, each once; bounding_radius: no point of the grain is
  // farther from cg.
  void insert(std::uint32_t id, Vec3 cg, double bounding_radius);

  std::size_t levels() const { return levels_.size(); }

  // Appends to out every grain below `limit` (and periodic image) whose bounds overlap q, in
  // ascending id order.
  void query(const Aabb& q, const SettledStore& store, std::vector<CandidateGrain>& out,
             std::uint32_t limit = kAllGrains) const;

 private:
  static constexpr std::uint32_t kEnd = std::numeric_limits<std::uint32_t>::max();

  struct Level {
    double cell = 0.0;
    double reach = 0.0;  // the largest bounding radius it may hold (level 0: any, see query)
    int nx = 1, ny = 1, nz = 1;
    std::unique_ptr<std::atomic<std::uint32_t>[]> head;  // newest grain of each cell, or kEnd
  };

  static int cell_index(double v, double lo, double cell, int n);
  void query_image(const Aabb& q, Vec3 offset, const SettledStore& store, std::vector<CandidateGrain>& out,
                   std::uint32_t limit) const;

  Vec3 origin_, size_;
  bool periodic_;
  std::vector<Level> levels_;            // coarsest first
  AppendOnlyArray<std::uint32_t> next_;  // per grain: the next older one in its cell
  std::uint32_t inserted_ = 0;
};

}  // namespace s3d

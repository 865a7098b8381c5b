// Uniform grid of cubic finite volumes (paper sections 5 and 8.1). Each cell lists the settled
// grains whose centre of gravity lies inside it; a query returns the grains whose bounding box
// meets a query box, coarse to fine: cells within reach of the box, then each grain's box.
//
// Periodic sides: a grain near a side is also seen at its image one box length over. A query
// returns (grain, offset) pairs; the caller adds the offset to the grain's stored coordinates.
// Grains are stored once, at the position where they settled.
#pragma once

#include <cstdint>
#include <vector>

#include "geometry.h"
#include "settled_store.h"

namespace s3d {

// The regions a grain's pathway depended on: every box it asked the grid about (or, for a
// rotation sweep, the smaller region the grain actually swept up to its contact: grains outside
// it cannot change the first contact). Speculative parallel settling (simulation.cpp) keeps a
// grain's result only if no grain settled since its snapshot overlaps one of them: then the
// result is the one sequential settling gives.
using QueryLog = std::vector<Aabb>;

struct CandidateGrain {
  std::uint32_t id = 0;
  Vec3 offset{};  // periodic image shift (zero without periodic sides)
};

class FiniteVolumeGrid {
 public:
  // Covers the box's x and z; in y from the floor up to `height` (cells above collect the rest).
  FiniteVolumeGrid(Vec3 origin, Vec3 size, double height, double cell_size, bool periodic);

  void insert(std::uint32_t id, Vec3 cg);

  // Appends to out every grain (and periodic image) whose bounds overlap q, in ascending id order.
  void query(const Aabb& q, const SettledStore& store, std::vector<CandidateGrain>& out) const;

  double cell_size() const { return cell_; }

 private:
  int cell_index(double v, double lo, int n) const;
  void query_image(const Aabb& q, Vec3 offset, const SettledStore& store,
                   std::vector<CandidateGrain>& out) const;

  Vec3 origin_, size_;
  double cell_;
  bool periodic_;
  int nx_, ny_, nz_;
  std::vector<std::vector<std::uint32_t>> cells_;
};

}  // namespace s3d

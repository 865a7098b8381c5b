// Embree scene of the settled triangles, for vertical ray queries (preselection, paper 8.1).
//
// A ray cast straight down from a falling vertex finds the settled triangle right below it; its
// exact double-precision distance (recomputed with the kernel, Embree itself is single precision)
// bounds the drop, so only settled grains between that bound and the falling grain need the full
// kernels. The bound only prunes: a ray that misses, or a float hit the double kernel rejects,
// just gives no bound, never a wrong contact.
//
// One Embree geometry per settled grain (geomID = grain id) sharing the topology's index buffer.
// Coordinates are stored relative to the box origin so that a box far from the origin keeps float
// precision. Rebuilding the BVH after every grain would cost O(n) per grain; instead the newest
// grains wait in the grid until enough have come (a quarter of those already indexed, at least
// 64), then all are committed at once: the rebuild work over a run stays a small multiple of one
// build.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "geometry.h"
#include "settled_store.h"

namespace s3d {

struct RayHit {
  std::uint32_t grain = 0;
  std::uint32_t triangle = 0;  // local triangle id
};

class RayIndex {
 public:
  RayIndex(const SettledStore& store, Vec3 origin);
  ~RayIndex();
  RayIndex(const RayIndex&) = delete;
  RayIndex& operator=(const RayIndex&) = delete;

  // Brings newly settled grains into the BVH when enough are waiting (update_due()). No query may
  // run meanwhile.
  void update();
  bool update_due() const;
  // Grains [0, indexed()) are in the BVH; later ones are only in the grid.
  std::uint32_t indexed() const { return indexed_; }

  // First settled triangle below p (ray from p towards -y), among indexed grains.
  bool first_below(Vec3 p, RayHit& hit) const;

 private:
  void commit();

  const SettledStore& store_;
  Vec3 origin_;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::uint32_t indexed_ = 0;
};

}  // namespace s3d

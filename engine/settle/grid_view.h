// What one grain's pathway sees of the settled grains: the finite-volume grid and the store up to
// the snapshot it started from, and a record of every region it looked at.
//
// Speculative parallel settling (speculative_scheduler.h) runs pathways against snapshots while
// newer grains are committed, and keeps a result only if no grain committed since its snapshot
// lies in one of the recorded regions: then the result is the one sequential settling gives. The
// view is where both halves of that contract live: queries never return a grain at or above the
// snapshot, and what a stage depended on is recorded here (a query box, or for a rotation sweep
// the smaller region the grain actually swept up to its contact: grains outside it cannot change
// the first contact).
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <vector>

#include "finite_volume_grid.h"
#include "settled_store.h"

namespace s3d {

using QueryLog = std::vector<Aabb>;

class GridView {
 public:
  GridView(const FiniteVolumeGrid& grid, const SettledStore& store) : grid_(grid), store_(store) {}

  // For the next pathway: the grains it may see, and where to record (null: nowhere).
  void begin(std::uint32_t snapshot, QueryLog* log) {
    snapshot_ = snapshot;
    log_ = log;
    for (Cached& c : cached_) c.valid = false;
  }

  // Candidate grains whose bounds meet q (ascending id, periodic images as offsets); the region
  // is recorded.
  void query(const Aabb& q, std::vector<CandidateGrain>& out) {
    record(q);
    search(q, out);
  }
  // The same without recording: the caller records the region its result depends on.
  //
  // A query inside one of the last few boxes searched (the contact search after a turn lies in
  // the sphere the turn's sweep searched) filters that answer instead of walking the grid: the
  // grid's answer is exactly the grains below the snapshot whose bounds meet the box, by the
  // same test, so the filtered list is the same list in the same order.
  void search(const Aabb& q, std::vector<CandidateGrain>& out) {
    // The grains it can see: the snapshot's, or all of them while grains are still added (a
    // view without a snapshot), so an answer is only reused while that count stands.
    const std::uint32_t visible = std::min(snapshot_, store_.size());
    for (const Cached& c : cached_) {
      if (!c.valid || c.visible != visible || !contains(c.box, q)) continue;
      for (const CandidateGrain& g : c.grains)
        if (store_.grain(g.id).bounds.overlaps(q.translated(-g.offset))) out.push_back(g);
      return;
    }
    const std::size_t first = out.size();
    grid_.query(q, store_, out, snapshot_);
    Cached& c = cached_[next_];
    next_ = (next_ + 1) % kCached;
    c.valid = true;
    c.visible = visible;
    c.box = q;
    c.grains.assign(out.begin() + static_cast<std::ptrdiff_t>(first), out.end());
  }
  void record(const Aabb& region) {
    if (log_) log_->push_back(region);
  }

  bool recording() const { return log_ != nullptr; }
  const SettledStore& store() const { return store_; }
  std::uint32_t snapshot() const { return snapshot_; }

 private:
  static bool contains(const Aabb& outer, const Aabb& inner) {
    return outer.lo.x <= inner.lo.x && outer.lo.y <= inner.lo.y && outer.lo.z <= inner.lo.z &&
           inner.hi.x <= outer.hi.x && inner.hi.y <= outer.hi.y && inner.hi.z <= outer.hi.z;
  }
  struct Cached {
    bool valid = false;
    std::uint32_t visible = 0;
    Aabb box;
    std::vector<CandidateGrain> grains;
  };
  static constexpr std::size_t kCached = 4;

  const FiniteVolumeGrid& grid_;
  const SettledStore& store_;
  std::array<Cached, kCached> cached_;
  std::size_t next_ = 0;
  std::uint32_t snapshot_ = kAllGrains;
  QueryLog* log_ = nullptr;
};

}  // namespace s3d

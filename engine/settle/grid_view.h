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
  }

  // Candidate grains whose bounds meet q (ascending id, periodic images as offsets); the region
  // is recorded.
  void query(const Aabb& q, std::vector<CandidateGrain>& out) {
    record(q);
    search(q, out);
  }
  // The same without recording: the caller records the region its result depends on.
  void search(const Aabb& q, std::vector<CandidateGrain>& out) const { grid_.query(q, store_, out, snapshot_); }
  void record(const Aabb& region) {
    if (log_) log_->push_back(region);
  }

  bool recording() const { return log_ != nullptr; }
  const SettledStore& store() const { return store_; }
  std::uint32_t snapshot() const { return snapshot_; }

 private:
  const FiniteVolumeGrid& grid_;
  const SettledStore& store_;
  std::uint32_t snapshot_ = kAllGrains;
  QueryLog* log_ = nullptr;
};

}  // namespace s3d

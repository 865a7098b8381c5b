// What the moving grain touches in its current pose: every feature pair (vertex-face both ways,
// edge-edge) closer than the contact tolerance, plus the floor and the side walls, merged into
// one contact per touching spot.
//
// The pathway asks this after every move instead of carrying contacts along as bookkeeping, so a
// decision (stable? pivot? hinge?) always rests on the geometry as it is, the same way the pack
// tests judge the result.
#pragma once

#include <vector>

#include "boundary.h"
#include "contact.h"
#include "falling_grain.h"
#include "finite_volume_grid.h"
#include "settled_store.h"

namespace s3d {

class ContactFinder {
 public:
  ContactFinder(const SettledStore& store, const FiniteVolumeGrid& grid, const Boundary& boundary);

  // Contacts within kContactRelTol x the grain's sieve diameter, in a deterministic order, and
  // the feature pairs behind them.
  void find(const FallingGrain& grain, ContactSet& out, TouchingPairs& pairs);

  // Records every grid query box into `log` (null: no recording).
  void log_queries(QueryLog* log) { log_ = log; }

 private:
  void add(ContactSet& raw, Vec3 point, Vec3 normal, ContactKind kind, std::uint32_t other,
           bool normal_moves) const;

  const SettledStore& store_;
  const FiniteVolumeGrid& grid_;
  QueryLog* log_ = nullptr;
  Boundary boundary_;
  std::vector<Vec3> world_;
  std::vector<Aabb> tri_box_, patch_box_;
  std::vector<CandidateGrain> candidates_;
  std::vector<Vec3> settled_;
  ContactSet raw_;
};

}  // namespace s3d

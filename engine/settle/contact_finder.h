// What the moving grain touches in its current pose: every feature pair (vertex-face both ways,
// edge-edge) closer than the contact tolerance, plus the floor and the side walls, merged into
// one contact per touching spot.
//
// The pathway asks this after every move instead of carrying contacts along as bookkeeping, so a
// decision (stable? pivot? hinge?) always rests on the geometry as it is, the same way the pack
// tests judge the result. So it must be cheap: it runs in stages (contact_finder.cpp), and of a
// settled grain's triangles only those in the region where its box meets the moving grain's are
// paired, each pair first through a plane-distance bound that discards most of them before any
// exact closest-point computation.
#pragma once

#include <vector>

#include "boundary.h"
#include "contact.h"
#include "falling_grain.h"
#include "grid_view.h"
#include "kernels/simd_isa.h"
#include "settle3d/kernel_variant.h"
#include "settled_store.h"
#include "visit_stamps.h"

namespace s3d {

struct ContactSearchStats {
  std::uint64_t searches = 0;
  std::uint64_t candidate_grains = 0, visited_grains = 0;  // from the grid; with triangles in the overlap
  std::uint64_t bounded_pairs = 0;  // triangle pairs whose boxes meet: the plane bound's input
  std::uint64_t exact_pairs = 0;    // pairs that passed it: exact closest points computed
};

class ContactFinder {
 public:
  ContactFinder(GridView& view, const Boundary& boundary, KernelVariant kernels = KernelVariant::batched);

  // Contacts within kContactRelTol x the grain's sieve diameter, in a deterministic order, and
  // the feature pairs behind them.
  void find(const FallingGrain& grain, ContactSet& out, TouchingPairs& pairs);

  const ContactSearchStats& stats() const { return stats_; }

 private:
  void add(ContactSet& raw, Vec3 point, Vec3 normal, ContactKind kind, std::uint32_t other,
           bool normal_moves) const;
  void prepare_moving(const FallingGrain& grain);
  void find_planes(TouchingPairs& pairs);
  void find_grain(const FallingGrain& grain, const CandidateGrain& c, TouchingPairs& pairs);
  std::size_t gather_near(std::uint32_t moving_triangles, const Aabb& region);
  std::size_t overlapping_near(const Aabb& sb, std::size_t near_count);
  void merge(double size, ContactSet& out);

  GridView& view_;
  const SettledStore& store_;
  Boundary boundary_;
  ContactSearchStats stats_;
  double tol_ = 0.0;
  std::vector<Vec3> world_;
  Aabb bounds_;
  std::vector<Aabb> tri_box_, patch_box_;  // the moving grain's triangles and patches
  std::uint32_t moving_per_patch_ = 1;
  std::vector<CandidateGrain> candidates_;
  std::vector<std::uint32_t> near_;  // moving triangles in the overlap with the settled grain (the first near_count)
  std::vector<double> near_box_[6];   // their boxes, lo x y z then hi x y z
  std::vector<double> near_hit_;      // which meet the settled triangle at hand
  std::vector<std::uint32_t> hit_;    // and where those are in near_
  bool batched_;
  kern::Isa isa_;
  std::vector<Vec3> settled_;  // the settled grain's vertices in hand, valid where marked
  VisitStamps settled_seen_;
  ContactSet raw_;
  std::vector<Vec3> normal_sum_;
};

}  // namespace s3d

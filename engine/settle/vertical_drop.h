// Vertical translation of the falling grain (paper sections 8.1, 9, 11 and Appendix A.1-A.2):
// how far it falls before its first contact with a settled grain or the floor.
//
// Preselection, coarse to fine (8.1):
//  1. a lower bound on the contact height from vertical rays (ray_index.h), and the floor;
//  2. candidate grains from the finite-volume grid in the column of the falling grain between
//     that bound and the grain (the cylinder of 8.1 cut down to the part that can still matter),
//     visited from the highest down so that each contact found prunes the rest;
//  3. per grain, patches of triangles whose box meets the falling grain's footprint, then
//     triangles that face the falling grain (normals, 8.1 step 3);
//  4. the kernels on every remaining feature pair: falling vertices down onto settled triangles,
//     settled vertices up onto falling triangles, and edges against edges.
// Post-selection (section 10): a vertex-face pair counts when the face looks up (settled) or down
// (falling). An edge-edge pair counts only when falling moves the edges into each other: the
// normal across both edges, oriented out of the settled solid, must point up. Two edges of faces
// that each face the right way can still cross so that falling separates them (a grain leaning
// on a ridge below the settled grain's equator).
// The largest CG height over all pairs is the contact; the result does not depend on the bound
// or the visiting order (max is exact), which keeps packs identical across thread counts.
#pragma once

#include <cstdint>
#include <vector>

#include "falling_grain.h"
#include "kernels/simd_isa.h"
#include "kernels/vertical_point_triangle.h"
#include "grid_view.h"
#include "ray_index.h"
#include "settle3d/kernel_variant.h"
#include "settled_store.h"
#include "visit_stamps.h"

namespace s3d {

struct DropResult {
  double cg_y = -std::numeric_limits<double>::infinity();  // CG height at first contact
  bool floor = false;            // first contact is the floor
  std::uint32_t grain = 0;       // else: the settled grain touched (lowest id among equals)
};

struct DropStats {
  std::uint64_t drops = 0;
  std::uint64_t rays = 0, ray_bounds = 0;
  std::uint64_t candidate_grains = 0, visited_grains = 0;
  std::uint64_t point_triangle_pairs = 0, triangle_point_pairs = 0, edge_edge_pairs = 0;
};

class VerticalDrop {
 public:
  VerticalDrop(GridView& view, const RayIndex* rays, double floor_y,
               KernelVariant kernels = KernelVariant::batched);

  // Drops the grain from its current height (from above everything when not yet placed).
  DropResult drop(const FallingGrain& grain);

  const DropStats& stats() const { return stats_; }


 private:
  void prepare_falling(const FallingGrain& grain);
  double ray_bound(const FallingGrain& grain, double cap);
  void gather(const CandidateGrain& c, double best);
  void evaluate(double cap, double& best, std::uint32_t id, DropResult& result);
  void point_triangle(Vec3 p, const kern::TriangleSoA& tri, std::size_t n);
  static bool edges_approach(Vec3 m10, Vec3 n10, Vec3 outward);

  GridView& view_;
  const SettledStore& store_;
  const RayIndex* rays_;
  double floor_y_;
  KernelVariant kernels_;
  kern::Isa isa_;
  DropStats stats_;

  // Falling grain features facing down, in the drop frame (world x and z, y relative to CG).
  std::vector<Vec3> fall_vertices_;
  std::vector<std::pair<Vec3, Vec3>> fall_edges_;
  std::vector<double> ft_[9];  // falling triangles, TriangleSoA columns
  Aabb footprint_;             // world x, z of the falling grain
  double offset_min_y_ = 0.0, offset_max_y_ = 0.0;
  double margin_ = 0.0;

  // Settled features of the grain being visited.
  std::vector<double> st_[9];  // triangles
  std::vector<double> sv_[3];  // vertices
  std::vector<double> se_[6];  // edges
  std::vector<Vec3> se_out_;   // per edge: outward direction of the settled solid there
  VisitStamps vertex_seen_, edge_seen_;  // per query: the falling grain's, then each settled one's
  std::vector<double> out_;
  std::vector<CandidateGrain> candidates_;
};

}  // namespace s3d

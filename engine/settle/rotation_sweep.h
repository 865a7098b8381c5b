// Rotation of the moving grain about an axis through its contacts (paper sections 8.2, 10, 11 and
// Appendix A.3-A.4): the smallest angle at which it meets a settled grain, the floor or a wall.
//
// The change of basis of eq. 7/8: the pivot goes to the origin and the axis to z, so the kernels
// only ever rotate about z. A sweep runs in stages, as the vertical drop does:
//  1. prepare the moving grain once: its vertices in the frame, the faces that turn outwards
//     somewhere (the others trail, section 10); then (index_leading) their vertices and edges
//     with axial, radial and angular extents, indexed along the axis (axial_index.h);
//  2. candidate grains from the finite-volume grid within the sphere the grain sweeps (periodic
//     images included), each with a lower bound on the angle at which the grain can reach it
//     (below), visited in ascending order of that bound; the visit stops once the bound passes
//     the best angle found, which is what the paper's disc-like swept volume (8.2) buys;
//  3. per grain, patches that meet the swept cylinder and whose own bound is below the best angle,
//     then triangles the turning grain can move into (velocity . normal < 0 somewhere on them: the
//     field is linear, so the corners decide); their feature pairs with overlapping axial, radial
//     and angular extents are gathered into fixed-width blocks (lane_block.h);
//  4. each block is evaluated by the batched kernels (kernels/rotation_batch.h) or, with
//     KernelVariant::reference, pair by pair by the scalar kernels; the first contact is the
//     smallest angle.
//
// The bound: every point of the leading features lies in their bounding box and sphere and is at
// most rho_max from the axis, so a turn by theta moves it by at most rho_max * theta (the chord is
// shorter than the arc). A box at distance d from both cannot be met before
// theta = (d - slack) / rho_max; the slack covers how far apart the kernels let features be at a
// contact (1e-7 of their distance from the pivot for edges).
//
// The first try: most turns end within a facet or two (at refinement 3 the median contact comes
// at 0.04 rad, 95 % below 0.15). A grain of 320 faces or more is first swept up to 1.5 facets'
// angular size only, with only the leading faces of the moving patches that can meet a ranked
// grain by then (the bound above, per patch: the patch's box and largest radius). Any contact
// below that angle involves those faces, so one found is the first contact; if none is found the
// full sweep follows. Callgrind, 1 thread: -24 % at refinement 3 (near-spheres), -4 % at 2
// (medium sand); no gain at refinement 1 (80 faces), where it stays off.
//
// The result is the minimum over pairs of what the kernels return, and every pruning step only
// drops pairs that cannot come below the best angle found so far, so neither the visiting order,
// the first try nor the kernel variant changes the angle (the packs are byte-identical).
#pragma once

#include <cstdint>
#include <vector>

#include "angular_arc.h"
#include "axial_index.h"
#include "boundary.h"
#include "contact.h"
#include "falling_grain.h"
#include "grid_view.h"
#include "lane_block.h"
#include "settle3d/kernel_variant.h"
#include "settled_store.h"

namespace s3d {

struct RotationAxis {
  Vec3 origin{};     // a point on the axis (a contact)
  Vec3 direction{};  // unit; turning by +angle about it (right-handed) moves the grain
};

struct SweepResult {
  double angle = std::numeric_limits<double>::infinity();  // first contact, or +inf
  ContactKind kind = ContactKind::grain;
  std::uint32_t other = 0;
};

struct SweepStats {
  std::uint64_t sweeps = 0;
  std::uint64_t candidate_grains = 0, visited_grains = 0;  // from the grid; not pruned by the bound
  std::uint64_t patches_tested = 0, patches_visited = 0;
  // Feature pairs handed to the kernels, and of those the ones the batched filter passed on to
  // the exact evaluation (reference variant: all of them).
  std::uint64_t point_triangle_pairs = 0, triangle_point_pairs = 0, edge_edge_pairs = 0;
  std::uint64_t exact_pairs = 0;
  std::uint64_t second_tries = 0;  // sweeps whose first try (sweep()) found no contact
};

class RotationSweep {
 public:
  // first_try: try small angles first (FirstTry, sweep()); the same answer without, only slower.
  RotationSweep(GridView& view, const Boundary& boundary, KernelVariant kernels = KernelVariant::batched,
                bool first_try = true);

  // When and how far the first try reaches: grains of at least min_triangles triangles, up to
  // `facets` times the angular size of a facet (sqrt(4 pi / triangles)). Tuned by callgrind
  // (docs/performance.md); tests set min_triangles = 0 to force it on coarse grains.
  struct FirstTry {
    std::size_t min_triangles = 320;
    double facets = 1.5;
  };
  void set_first_try(const FirstTry& f) { first_try_params_ = f; }

  // First contact when turning the grain about `axis` by up to max_angle. Grains in `touching`
  // (the grain's current contacts) are visited first among grains of equal bound. With `enough`,
  // the sweep may stop at the first contact it finds at or below that angle (a caller that only
  // needs to know whether the turn gets past it): a result at or below `enough` is then some
  // contact, not necessarily the first; above it, it is the first.
  SweepResult sweep(const FallingGrain& grain, const RotationAxis& axis, double max_angle,
                    const ContactSet& touching, double enough = -1.0);

  const SweepStats& stats() const { return stats_; }

 private:
  struct Frame {
    Vec3 origin, ex, ey, ez;
    Vec3 to(Vec3 p) const {
      const Vec3 d = p - origin;
      return {kern::dot(ex, d), kern::dot(ey, d), kern::dot(ez, d)};
    }
    Vec3 dir(Vec3 v) const { return {kern::dot(ex, v), kern::dot(ey, v), kern::dot(ez, v)}; }
  };
  struct Extent {
    double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
    void grow(double v) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    bool overlaps(const Extent& o, double tol) const { return lo <= o.hi + tol && o.lo <= hi + tol; }
  };
  struct Ranked {
    double bound;  // lower bound on the angle at which the grain can be met
    bool touching;
    CandidateGrain grain;
    Aabb box;  // its bounds at this image
  };

  void prepare_moving(const FallingGrain& grain, const RotationAxis& axis);
  void index_leading(const FallingGrain& grain, double limit);
  bool patch_can_meet(const Aabb& box, double rho, double limit) const;
  double first_try_angle(std::size_t triangles) const;
  void gather_ranked(double& best, bool& found, SweepResult& result);
  bool enough_found(double best, bool found) const { return found && best <= enough_; }
  void rank_candidates(const RotationAxis& axis, const ContactSet& touching);
  std::uint32_t next_stamp();
  double bound_to(const Aabb& box) const;
  double angle_bound(double distance, double rho) const;
  void sweep_planes(double& best, bool& found, SweepResult& result) const;
  void gather_grain(const CandidateGrain& c, double& best, bool& found);
  void flush(double& best, bool& found);

  GridView& view_;
  const SettledStore& store_;
  Boundary boundary_;
  bool batched_;
  kern::Isa isa_;
  FirstTry first_try_params_;  // first_try = false: min_triangles beyond any grain
  SweepStats stats_;

  // Stage 1: the moving grain in the frame; leading features with their axial (z), radial and
  // angular extents.
  struct LeadTriangle {
    std::uint32_t id;
    double zlo, zhi;
    AngularArc arc;
  };
  struct LeadEdge {
    std::uint32_t v0, v1;
    double zlo, zhi, rlo, rhi;
    AngularArc arc;
  };
  static_assert(sizeof(LeadEdge) == 64, "one cache line a leading edge");
  // The moving grain's data of a sweep (prepare_moving, index_leading).
  struct Moving {
    Frame frame;
    double size = 0.0, tol = 0.0, near_axis = 0.0;
    std::vector<Vec3> vertices;  // all vertices
    std::vector<double> radius;  // their distance from the axis
    std::vector<double> phi;     // and angle about it (taken when the vertex is first indexed)
    std::vector<std::uint32_t> phi_stamp;
    std::uint32_t phi_stamp_value = 0;
    std::vector<std::uint32_t> leading;          // faces that turn outwards somewhere, ascending
    std::vector<std::uint32_t> lead_vertex_all;  // their vertices (the floor and walls sweep these)
    std::vector<LeadTriangle> lead_tri;          // the indexed ones of those faces (index_leading)
    const Topology* topology = nullptr;          // the grain in motion's (settled grains may differ)
    std::vector<std::uint32_t> lead_vertex;
    std::vector<LeadEdge> lead_edge;
    AxialIndex vertex_index, tri_index, edge_index;  // indices into the lead_* lists
    Extent z_extent, rho_extent;  // axial and radial extent of the leading vertices
    Aabb lead_box;                // their world bounding box
    Vec3 cg{};
    double lead_radius = 0.0;  // their largest distance from the CG
    double bound_slack = 0.0;  // mm
    double reach = 0.0;        // largest distance of a vertex from the pivot
  };
  Moving m_;
  double enough_ = -1.0;  // sweep()'s `enough`

  // Stage 2.
  std::vector<CandidateGrain> candidates_;
  std::vector<Ranked> ranked_;

  // Stage 3: the settled grain being visited, in the frame.
  struct Visit {
    std::vector<Vec3> vertices;
    std::vector<double> radius, phi;
    std::vector<std::uint32_t> ready;  // stamp: vertex already in the frame
    std::vector<std::uint32_t> vertex_stamp, edge_stamp, moving_vertex_stamp, moving_edge_stamp;
    std::uint32_t stamp = 0;
  };
  Visit s_;

  // Stage 4: gathered pairs. Moving point vs settled triangle (sense +1), settled point vs
  // moving triangle (sense -1), moving edge vs settled edge with the settled outward direction.
  struct Gathered {
    LaneBlock<12> point_triangle, triangle_point;
    LaneBlock<15> edge_edge;
  };
  Gathered pairs_;
};

}  // namespace s3d

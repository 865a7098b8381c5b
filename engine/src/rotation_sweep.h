// Rotation of the moving grain about an axis through its contacts (paper sections 8.2, 10, 11 and
// Appendix A.3-A.4): the smallest angle at which it meets a settled grain, the floor or a wall.
//
// The change of basis of eq. 7/8: the pivot goes to the origin and the axis to z, so the kernels
// only ever rotate about z. Preselection (8.2), coarse to fine:
//  1. grains from the finite-volume grid within the sphere the grain sweeps (its farthest point
//     from the pivot), periodic images included;
//  2. per grain, patches meeting that sphere, then triangles whose axial extent meets the
//     grain's and that the turning grain can move into (velocity . normal < 0 somewhere on them:
//     the field is linear, so checking the corners decides);
//  3. moving faces that turn outwards somewhere (the others trail), their vertices and edges;
//  4. kernels on pairs whose axial and radial extents overlap, each pruned by the best angle so far.
#pragma once

#include <cstdint>
#include <vector>

#include "angular_arc.h"
#include "axial_bins.h"
#include "boundary.h"
#include "contact.h"
#include "falling_grain.h"
#include "finite_volume_grid.h"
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
  std::uint64_t sweeps = 0, candidate_grains = 0;
  std::uint64_t point_triangle_pairs = 0, triangle_point_pairs = 0, edge_edge_pairs = 0;
};

class RotationSweep {
 public:
  RotationSweep(const SettledStore& store, const FiniteVolumeGrid& grid, const Boundary& boundary);

  // First contact when turning the grain about `axis` by up to max_angle. Grains in `touching`
  // (the grain's current contacts) are visited first: the next contact is usually with one of
  // them, and a close first hit prunes the rest (the result does not depend on the order).
  SweepResult sweep(const FallingGrain& grain, const RotationAxis& axis, double max_angle,
                    const ContactSet& touching);

  const SweepStats& stats() const { return stats_; }

  // Records every grid query box into `log` (null: no recording).
  void log_queries(QueryLog* log) { log_ = log; }

 private:
  struct Frame {
    Vec3 origin, ex, ey, ez;
    Vec3 to(Vec3 p) const {
      const Vec3 d = p - origin;
      return {kern::dot(ex, d), kern::dot(ey, d), kern::dot(ez, d)};
    }
    Vec3 dir(Vec3 v) const { return {kern::dot(ex, v), kern::dot(ey, v), kern::dot(ez, v)}; }
  };

  const SettledStore& store_;
  const FiniteVolumeGrid& grid_;
  QueryLog* log_ = nullptr;
  Boundary boundary_;
  SweepStats stats_;

  // Moving grain in the frame; leading features with their axial (z) and radial extents.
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
  std::vector<Vec3> mv_;      // all vertices
  std::vector<double> mrad_;  // their distance from the axis
  std::vector<double> mphi_;  // and angle about it
  std::vector<LeadTriangle> lead_tri_;  // faces that turn outwards somewhere
  std::vector<std::uint32_t> lead_vertex_;
  std::vector<LeadEdge> lead_edge_;
  std::vector<Vec3> mn_;  // face normals in the frame
  AxialBins vertex_bins_, tri_bins_, edge_bins_;  // indices into the lead_* lists
  // Settled grain being visited, in the frame.
  std::vector<Vec3> sv_;
  std::vector<double> srad_, sphi_;
  std::vector<std::uint32_t> ready_;  // stamp: vertex already in the frame
  std::vector<std::uint32_t> vertex_stamp_, edge_stamp_, mvertex_stamp_, medge_stamp_;
  std::uint32_t stamp_ = 0;
  std::vector<CandidateGrain> candidates_;
};

}  // namespace s3d

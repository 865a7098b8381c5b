// The settled store: every settled grain's geometry in flat structure-of-arrays buffers, plus a
// cold per-grain record. Settled grains never move, so these buffers are read-only input for the
// kernels once written (Box2D keeps its static bodies the same way).
//
// Layout: all grains of a run share one topology (GrainLibrary::topology), so grain g owns
// vertices [g * V, (g + 1) * V) and triangles [g * F, (g + 1) * F); triangle corners and edges are
// looked up in the shared topology. Per-triangle outward normals are stored because preselection
// reads them for every candidate (paper section 5: "the normal vector for each triangle is
// calculated as well").
//
// Patches: refinement appends the four children of triangle t at 4t..4t+3, so the triangles that
// descend from one coarse triangle are contiguous. A patch is such a run of (at most) 16
// triangles; its box and the largest n_y of its triangles let preselection skip 16 triangles at a
// time, which keeps refinement 5 (20480 triangles a grain) affordable.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <span>
#include <vector>

#include "geometry.h"
#include "mesh.h"

namespace s3d {

// Cold record: what analysis and exports need, never touched by the kernels.
struct SettledGrain {
  std::uint64_t stream_index = 0;  // which generated grain this was
  std::uint32_t class_id = 0, kind = 0, fraction = 0;
  double sieve_diameter = 0.0, volume = 0.0, area = 0.0, mass_g = 0.0, max_diameter = 0.0;
  double bounding_radius = 0.0;
  Vec3 cg{};
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Aabb bounds;
  std::uint32_t steps = 0;  // pathway steps it took
};

class SettledStore {
 public:
  explicit SettledStore(const Topology& topology);

  // Appends a grain with its posed vertices (world coordinates); returns its id.
  std::uint32_t add(const SettledGrain& grain, std::span<const Vec3> world_vertices);

  std::size_t size() const { return grains_.size(); }
  const Topology& topology() const { return topology_; }
  std::uint32_t vertices_per_grain() const { return topology_.vertex_count; }
  std::uint32_t triangles_per_grain() const {
    return static_cast<std::uint32_t>(topology_.triangles.size());
  }
  const SettledGrain& grain(std::uint32_t id) const { return grains_[id]; }
  const std::vector<SettledGrain>& grains() const { return grains_; }

  Vec3 vertex(std::uint32_t grain, std::uint32_t local) const {
    const std::size_t i = std::size_t(grain) * vertices_per_grain() + local;
    return {vx_[i], vy_[i], vz_[i]};
  }
  Vec3 normal(std::uint32_t grain, std::uint32_t local_triangle) const {
    const std::size_t i = std::size_t(grain) * triangles_per_grain() + local_triangle;
    return {nx_[i], ny_[i], nz_[i]};
  }
  double normal_y(std::uint32_t grain, std::uint32_t local_triangle) const {
    return ny_[std::size_t(grain) * triangles_per_grain() + local_triangle];
  }
  // Raw vertex arrays of one grain (x, y, z), for exports and the ray index.
  std::span<const double> xs(std::uint32_t grain) const { return slice(vx_, grain); }
  std::span<const double> ys(std::uint32_t grain) const { return slice(vy_, grain); }
  std::span<const double> zs(std::uint32_t grain) const { return slice(vz_, grain); }
  void copy_vertices(std::uint32_t grain, std::vector<Vec3>& out) const;

  std::uint32_t triangles_per_patch() const { return triangles_per_patch_; }
  std::uint32_t patches_per_grain() const { return patches_per_grain_; }
  const Aabb& patch_bounds(std::uint32_t grain, std::uint32_t patch) const {
    return patch_bounds_[std::size_t(grain) * patches_per_grain_ + patch];
  }
  double patch_max_normal_y(std::uint32_t grain, std::uint32_t patch) const {
    return patch_max_ny_[std::size_t(grain) * patches_per_grain_ + patch];
  }

  double top() const { return top_; }                     // highest settled point, mm
  double largest_radius() const { return largest_radius_; }  // largest bounding radius, mm

 private:
  std::span<const double> slice(const std::vector<double>& v, std::uint32_t grain) const {
    return {v.data() + std::size_t(grain) * vertices_per_grain(), vertices_per_grain()};
  }

  Topology topology_;
  std::vector<SettledGrain> grains_;
  std::vector<double> vx_, vy_, vz_;
  std::vector<double> nx_, ny_, nz_;
  std::uint32_t triangles_per_patch_ = 1, patches_per_grain_ = 1;
  std::vector<Aabb> patch_bounds_;
  std::vector<double> patch_max_ny_;
  double top_ = -std::numeric_limits<double>::infinity();
  double largest_radius_ = 0.0;
};

}  // namespace s3d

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
//
// Concurrency: one thread appends (the run loop's commit) while workers settle grains against
// the grains that were there when they started (their snapshot). The buffers are append-only
// arrays whose blocks never move (append_only_array.h), and size() is advanced with release order
// after a grain is complete, so a reader that took size() as its snapshot reads only whole,
// unchanging grains. Blocks hold a power-of-two number of grains (about 1 MiB), so a grain's data
// are contiguous and found with a shift and a mask.
#pragma once

#include <Eigen/Geometry>
#include <atomic>
#include <cstdint>
#include <span>

#include "append_only_array.h"
#include "geometry.h"
#include "topology.h"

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
  // capacity: the most grains the store will hold (the run's grain cap; at most 2^32 - 2 and
  // 64 GiB of grains, beyond which add() throws std::length_error).
  SettledStore(const Topology& topology, std::uint64_t capacity);

  // Appends a grain with its posed vertices (world coordinates); returns its id. One writer.
  std::uint32_t add(const SettledGrain& grain, std::span<const Vec3> world_vertices);

  // The most grains it can hold (the capacity asked for, within the limits above).
  std::uint64_t capacity() const { return capacity_; }
  // Grains [0, size()) are complete; a reader's snapshot.
  std::uint32_t size() const { return size_.load(std::memory_order_acquire); }
  const Topology& topology() const { return topology_; }
  std::uint32_t vertices_per_grain() const { return topology_.vertex_count; }
  std::uint32_t triangles_per_grain() const { return triangles_; }
  const SettledGrain& grain(std::uint32_t id) const { return records_.block(id >> shift_)[id & mask_]; }

  Vec3 vertex(std::uint32_t grain, std::uint32_t local) const {
    const std::size_t i = vertex_index(grain, local);
    const std::size_t b = grain >> shift_;
    return {vx_.block(b)[i], vy_.block(b)[i], vz_.block(b)[i]};
  }
  Vec3 normal(std::uint32_t grain, std::uint32_t local_triangle) const {
    const std::size_t i = triangle_index(grain, local_triangle);
    const std::size_t b = grain >> shift_;
    return {nx_.block(b)[i], ny_.block(b)[i], nz_.block(b)[i]};
  }
  double normal_y(std::uint32_t grain, std::uint32_t local_triangle) const {
    return ny_.block(grain >> shift_)[triangle_index(grain, local_triangle)];
  }
  // Raw vertex arrays of one grain (x, y, z), for exports and the ray index.
  std::span<const double> xs(std::uint32_t grain) const { return slice(vx_, grain); }
  std::span<const double> ys(std::uint32_t grain) const { return slice(vy_, grain); }
  std::span<const double> zs(std::uint32_t grain) const { return slice(vz_, grain); }

  std::uint32_t triangles_per_patch() const { return triangles_per_patch_; }
  std::uint32_t patches_per_grain() const { return patches_per_grain_; }
  const Aabb& patch_bounds(std::uint32_t grain, std::uint32_t patch) const {
    return patch_bounds_.block(grain >> shift_)[patch_index(grain, patch)];
  }
  double patch_max_normal_y(std::uint32_t grain, std::uint32_t patch) const {
    return patch_max_ny_.block(grain >> shift_)[patch_index(grain, patch)];
  }

  // Highest settled point and largest bounding radius, mm. They only grow, and are updated
  // before a grain is published, so a reader's value covers at least every grain it can see.
  double top() const { return top_.load(std::memory_order_relaxed); }
  double largest_radius() const { return largest_radius_.load(std::memory_order_relaxed); }

 private:
  std::size_t vertex_index(std::uint32_t grain, std::uint32_t local) const {
    return std::size_t(grain & mask_) * topology_.vertex_count + local;
  }
  std::size_t triangle_index(std::uint32_t grain, std::uint32_t local) const {
    return std::size_t(grain & mask_) * triangles_ + local;
  }
  std::size_t patch_index(std::uint32_t grain, std::uint32_t patch) const {
    return std::size_t(grain & mask_) * patches_per_grain_ + patch;
  }
  std::span<const double> slice(const AppendOnlyArray<double>& v, std::uint32_t grain) const {
    return {v.block(grain >> shift_) + vertex_index(grain, 0), vertices_per_grain()};
  }

  Topology topology_;
  std::uint32_t triangles_ = 0;
  std::uint32_t triangles_per_patch_ = 1, patches_per_grain_ = 1;
  std::uint32_t shift_ = 0, mask_ = 0;  // grains per block = 1 << shift_
  std::uint64_t capacity_ = 0;
  AppendOnlyArray<SettledGrain> records_;
  AppendOnlyArray<double> vx_, vy_, vz_;
  AppendOnlyArray<double> nx_, ny_, nz_;
  AppendOnlyArray<Aabb> patch_bounds_;
  AppendOnlyArray<double> patch_max_ny_;
  std::atomic<std::uint32_t> size_{0};
  std::atomic<double> top_{-std::numeric_limits<double>::infinity()};
  std::atomic<double> largest_radius_{0.0};
};

}  // namespace s3d

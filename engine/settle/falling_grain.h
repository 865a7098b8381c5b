// Hot state of the grain in motion: its pose and its vertices and normals in world orientation.
// Only this grain moves; everything it collides with is read-only (settled store, floor, walls).
//
// Vertex positions are kept as offsets from the centre of gravity (R * prototype vertex). The
// kernels take world x and z but y relative to the CG, so a vertical drop yields the CG height at
// contact directly, independent of where the grain started (reproducible to the last bit).
#pragma once

#include <Eigen/Geometry>
#include <limits>
#include <vector>

#include "geometry.h"
#include "grain_stream.h"
#include "topology.h"

namespace s3d {

class FallingGrain {
 public:
  FallingGrain(const GrainSpec& spec, const Topology& topology);

  const GrainSpec& spec() const { return *spec_; }
  const Topology& topology() const { return *topology_; }

  // Sets the orientation (recomputes offsets and normals) and the CG position.
  void set_pose(const Eigen::Quaterniond& orientation, Vec3 cg);
  void set_cg(Vec3 cg) { cg_ = cg; }

  const Eigen::Quaterniond& orientation() const { return orientation_; }
  Vec3 cg() const { return cg_; }
  bool placed() const { return cg_.y != kUnplaced; }

  const std::vector<Vec3>& offsets() const { return offsets_; }  // vertex - CG
  const std::vector<Vec3>& normals() const { return normals_; }  // per triangle, unit
  const Aabb& offset_bounds() const { return offset_bounds_; }
  Vec3 vertex(std::uint32_t i) const { return cg_ + offsets_[i]; }
  void world_vertices(std::vector<Vec3>& out) const;

  // Before its first contact a grain has no height: it is above everything.
  static constexpr double kUnplaced = std::numeric_limits<double>::infinity();

 private:
  const GrainSpec* spec_;
  const Topology* topology_;
  Eigen::Quaterniond orientation_;
  Vec3 cg_{0.0, kUnplaced, 0.0};
  std::vector<Vec3> offsets_;
  std::vector<Vec3> normals_;
  std::vector<double> normal_columns_;  // scratch of set_pose
  Aabb offset_bounds_;
};

}  // namespace s3d

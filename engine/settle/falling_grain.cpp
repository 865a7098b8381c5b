#include "falling_grain.h"

namespace s3d {

FallingGrain::FallingGrain(const GrainSpec& spec, const Topology& topology)
    : spec_(&spec), topology_(&topology) {
  set_pose(spec.orientation, {spec.x, kUnplaced, spec.z});
}

void FallingGrain::set_pose(const Eigen::Quaterniond& orientation, Vec3 cg) {
  orientation_ = orientation.normalized();
  const Rotation rotation = Rotation::from_quaternion(orientation_);
  cg_ = cg;
  const auto& proto = spec_->prototype.vertices;
  offsets_.resize(proto.size());
  offset_bounds_ = Aabb{};
  for (std::size_t i = 0; i < proto.size(); ++i) {
    offsets_[i] = rotation.apply(proto[i]);
    offset_bounds_.grow(offsets_[i]);
  }
  normals_.resize(topology_->triangles.size());
  for (std::size_t t = 0; t < normals_.size(); ++t)
    normals_[t] = triangle_normal(offsets_, topology_->triangles[t]);
}

void FallingGrain::world_vertices(std::vector<Vec3>& out) const {
  out.resize(offsets_.size());
  for (std::size_t i = 0; i < offsets_.size(); ++i) out[i] = cg_ + offsets_[i];
}

}  // namespace s3d

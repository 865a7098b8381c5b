#include "falling_grain.h"

#include "kernels/triangle_normals.h"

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
  const std::size_t n = topology_->triangles.size();
  normals_.resize(n);
  normal_columns_.resize(3 * n);
  // The same normals as triangle_normal(offsets_, triangle), batched (kernels/triangle_normals.h)
  // on the widest instruction set the CPU has: every set gives the same bits, so --kernels (which
  // picks the contact kernels) has nothing to choose here.
  static_assert(sizeof(Triangle) == 3 * sizeof(std::uint32_t));
  static const kern::Isa isa = kern::best_isa();
  kern::triangle_normals(offsets_.data(), &topology_->triangles[0].v[0], n, normal_columns_.data(),
                         normal_columns_.data() + n, normal_columns_.data() + 2 * n, normals_.data(), isa);
}

void FallingGrain::world_vertices(std::vector<Vec3>& out) const {
  out.resize(offsets_.size());
  for (std::size_t i = 0; i < offsets_.size(); ++i) out[i] = cg_ + offsets_[i];
}

}  // namespace s3d

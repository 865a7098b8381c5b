#include "ray_index.h"

#include <embree3/rtcore.h>

#include <limits>
#include <stdexcept>
#include <string>

namespace s3d {

struct RayIndex::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  // Float vertex buffers, one per grain, relative to the box origin. Embree reads 16 bytes at the
  // last vertex, hence the padding float.
  std::vector<std::vector<float>> vertices;
};

RayIndex::RayIndex(const SettledStore& store, Vec3 origin)
    : store_(store), origin_(origin), impl_(std::make_unique<Impl>()) {
  impl_->device = rtcNewDevice("verbose=0");
  if (!impl_->device) throw std::runtime_error("Embree: cannot create a device");
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_LOW);
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_DYNAMIC);
  rtcCommitScene(impl_->scene);
}

RayIndex::~RayIndex() {
  if (impl_->scene) rtcReleaseScene(impl_->scene);
  if (impl_->device) rtcReleaseDevice(impl_->device);
}

bool RayIndex::update_due() const {
  const auto waiting = store_.size() - indexed_;
  return waiting >= std::max<std::size_t>(64, indexed_ / 4);
}

void RayIndex::update() {
  if (update_due()) commit();
}

void RayIndex::commit() {
  for (auto g = indexed_; g < store_.size(); ++g) {
    // The index buffer is shared with the store's topology, which never moves.
    const Topology& topo = store_.topology(g);
    RTCGeometry geom = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto& buf = impl_->vertices.emplace_back(std::size_t(topo.vertex_count) * 3 + 1, 0.0f);
    const auto xs = store_.xs(g), ys = store_.ys(g), zs = store_.zs(g);
    for (std::uint32_t i = 0; i < topo.vertex_count; ++i) {
      buf[3 * i + 0] = static_cast<float>(xs[i] - origin_.x);
      buf[3 * i + 1] = static_cast<float>(ys[i] - origin_.y);
      buf[3 * i + 2] = static_cast<float>(zs[i] - origin_.z);
    }
    rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, buf.data(), 0,
                               3 * sizeof(float), topo.vertex_count);
    rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                               topo.triangles.data(), 0, sizeof(Triangle), topo.triangles.size());
    rtcCommitGeometry(geom);
    rtcAttachGeometryByID(impl_->scene, geom, g);
    rtcReleaseGeometry(geom);
  }
  rtcCommitScene(impl_->scene);
  indexed_ = static_cast<std::uint32_t>(store_.size());
}

bool RayIndex::first_below(Vec3 p, RayHit& hit) const {
  if (indexed_ == 0) return false;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh{};
  rh.ray.org_x = static_cast<float>(p.x - origin_.x);
  rh.ray.org_y = static_cast<float>(p.y - origin_.y);
  rh.ray.org_z = static_cast<float>(p.z - origin_.z);
  rh.ray.dir_x = 0.0f;
  rh.ray.dir_y = -1.0f;
  rh.ray.dir_z = 0.0f;
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = std::numeric_limits<float>::infinity();
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &context, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
  hit.grain = rh.hit.geomID;
  hit.triangle = rh.hit.primID;
  return true;
}

}  // namespace s3d

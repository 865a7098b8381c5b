// Porosity of sub-regions of the box: an interior window (away from walls, floor and top, for
// comparison with bulk values) and slabs along an axis (profiles). Grains are clipped exactly to
// each region, as for the total porosity.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <string>

#include "box_clip.h"
#include "pack_geometry.h"
#include "settle3d/analysis.h"
#include "settle3d/errors.h"

namespace s3d {
namespace {

Aabb to_aabb(const Region& r) { return {{r.lo[0], r.lo[1], r.lo[2]}, {r.hi[0], r.hi[1], r.hi[2]}}; }

double component(Vec3 p, Axis a) { return a == Axis::x ? p.x : a == Axis::y ? p.y : p.z; }

}  // namespace

RegionPorosity porosity_in(const Pack& pack, const Region& region) {
  const Aabb box = to_aabb(region);
  const std::vector<Vec3> shifts = image_shifts(pack.scene);
  std::vector<double> per_grain(pack.grains.size(), 0.0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pack.grains.size()), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<Vec3> verts;
    for (std::size_t g = r.begin(); g != r.end(); ++g) {
      grain_vertices(pack, g, verts);
      for (const Vec3& s : shifts) per_grain[g] += measure_inside_box(verts, pack.triangles_of(g), box.translated(-1.0 * s)).volume;
    }
  });
  RegionPorosity p;
  p.volume_mm3 = (box.hi.x - box.lo.x) * (box.hi.y - box.lo.y) * (box.hi.z - box.lo.z);
  for (double v : per_grain) p.grain_volume_mm3 += v;  // in id order: the same sum every time
  p.porosity = 1.0 - p.grain_volume_mm3 / p.volume_mm3;
  return p;
}

Region interior_window(const Pack& pack, double margin_mm) {
  const Aabb b = pack_box(pack.scene);
  if (!(margin_mm >= 0.0) || !std::isfinite(margin_mm))
    throw InputError("window margin must be a non-negative number of mm, got " + std::to_string(margin_mm));
  const double side = pack.scene.sides == SidesMode::periodic ? 0.0 : margin_mm;
  Region w{{b.lo.x + side, b.lo.y + margin_mm, b.lo.z + side}, {b.hi.x - side, b.hi.y - margin_mm, b.hi.z - side}};
  for (int k = 0; k < 3; ++k)
    if (!(w.hi[k] > w.lo[k]))
      throw InputError("window margin " + std::to_string(margin_mm) + " mm leaves nothing of the box (" +
                       std::to_string(pack.scene.box_size[k]) + " mm along " + "xyz"[k] + ")");
  return w;
}

PorosityProfile porosity_profile(const Pack& pack, Axis axis, std::size_t slabs) {
  if (slabs == 0) throw InputError("a profile needs at least one slab");
  const Aabb box = pack_box(pack.scene);
  const double lo = component(box.lo, axis), hi = component(box.hi, axis);
  PorosityProfile p;
  p.axis = axis;
  p.slab_mm = (hi - lo) / static_cast<double>(slabs);
  const std::vector<Vec3> shifts = image_shifts(pack.scene);
  // Per grain, the volume it puts into each slab it spans; summed afterwards in grain order.
  std::vector<std::vector<std::pair<std::size_t, double>>> pieces(pack.grains.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pack.grains.size()), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<Vec3> verts;
    for (std::size_t g = r.begin(); g != r.end(); ++g) {
      grain_vertices(pack, g, verts);
      Aabb bounds;
      for (const Vec3& v : verts) bounds.grow(v);
      for (const Vec3& s : shifts) {
        const Aabb b = bounds.translated(s);
        if (!b.overlaps(box)) continue;
        const double a0 = std::max(component(b.lo, axis), lo), a1 = std::min(component(b.hi, axis), hi);
        const auto k0 = static_cast<std::size_t>(std::clamp(std::floor((a0 - lo) / p.slab_mm), 0.0, double(slabs - 1)));
        const auto k1 = static_cast<std::size_t>(std::clamp(std::floor((a1 - lo) / p.slab_mm), 0.0, double(slabs - 1)));
        for (std::size_t k = k0; k <= k1; ++k) {
          Aabb slab = box;
          const double s0 = lo + k * p.slab_mm, s1 = k + 1 == slabs ? hi : lo + (k + 1) * p.slab_mm;
          (axis == Axis::x ? slab.lo.x : axis == Axis::y ? slab.lo.y : slab.lo.z) = s0;
          (axis == Axis::x ? slab.hi.x : axis == Axis::y ? slab.hi.y : slab.hi.z) = s1;
          const double v = measure_inside_box(verts, pack.triangles_of(g), slab.translated(-1.0 * s)).volume;
          if (v > 0.0) pieces[g].emplace_back(k, v);
        }
      }
    }
  });
  std::vector<double> solid(slabs, 0.0);
  for (const auto& list : pieces)
    for (const auto& [k, v] : list) solid[k] += v;
  const double slab_volume = (box.hi.x - box.lo.x) * (box.hi.y - box.lo.y) * (box.hi.z - box.lo.z) / double(slabs);
  for (std::size_t k = 0; k < slabs; ++k) {
    p.centre_mm.push_back(lo + (k + 0.5) * p.slab_mm);
    p.porosity.push_back(1.0 - solid[k] / slab_volume);
  }
  if (axis == Axis::y)
    for (std::size_t l = 0; l + 1 < pack.scene.layers.size(); ++l)
      p.layer_tops_mm.push_back(pack.scene.box_origin[1] + pack.scene.layers[l].top_mm);
  return p;
}

}  // namespace s3d

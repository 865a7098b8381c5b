#include "box_clip.h"

#include <algorithm>

#include "kernels/halfspace_clip.h"

namespace s3d {
namespace {

void clip_soup(const std::vector<SoupTriangle>& in, Vec3 n, double d, std::vector<SoupTriangle>& out) {
  out.clear();
  bool have_anchor = false;
  Vec3 anchor{};
  std::vector<std::pair<Vec3, Vec3>> cuts;
  for (const SoupTriangle& t : in) {
    const kern::ClippedTriangle c = kern::clip_triangle_halfspace(t.v[0], t.v[1], t.v[2], n, d);
    for (int k = 1; k + 1 < c.count; ++k) out.push_back({{c.corner[0], c.corner[k], c.corner[k + 1]}, t.cap});
    if (c.cut) {
      if (!have_anchor) {
        anchor = c.entry;
        have_anchor = true;
      }
      cuts.emplace_back(c.entry, c.exit);
    }
  }
  // Cap: the cut edges reversed (entry -> exit), fanned from one point on the plane.
  for (const auto& [entry, exit] : cuts) out.push_back({{anchor, entry, exit}, true});
}

}  // namespace

void clip_to_box(std::span<const Vec3> vertices, std::span<const std::array<std::uint32_t, 3>> triangles,
                 const Aabb& box, std::vector<SoupTriangle>& soup) {
  soup.clear();
  Aabb bounds;
  for (const Vec3& v : vertices) bounds.grow(v);
  if (!bounds.overlaps(box)) return;
  soup.reserve(triangles.size());
  for (const auto& t : triangles) soup.push_back({{vertices[t[0]], vertices[t[1]], vertices[t[2]]}, false});
  // Only the faces the grain crosses need a cut.
  const struct {
    Vec3 n;
    double d;
    bool crossed;
  } planes[6] = {
      {{1, 0, 0}, box.hi.x, bounds.hi.x > box.hi.x},   {{-1, 0, 0}, -box.lo.x, bounds.lo.x < box.lo.x},
      {{0, 1, 0}, box.hi.y, bounds.hi.y > box.hi.y},   {{0, -1, 0}, -box.lo.y, bounds.lo.y < box.lo.y},
      {{0, 0, 1}, box.hi.z, bounds.hi.z > box.hi.z},   {{0, 0, -1}, -box.lo.z, bounds.lo.z < box.lo.z},
  };
  std::vector<SoupTriangle> next;
  for (const auto& p : planes) {
    if (!p.crossed) continue;
    clip_soup(soup, p.n, p.d, next);
    soup.swap(next);
  }
}

InsideMeasure measure_inside_box(std::span<const Vec3> vertices,
                                 std::span<const std::array<std::uint32_t, 3>> triangles,
                                 const Aabb& box) {
  InsideMeasure m;
  std::vector<SoupTriangle> soup;
  clip_to_box(vertices, triangles, box, soup);
  if (soup.empty()) return m;
  Aabb bounds;
  for (const Vec3& v : vertices) bounds.grow(v);
  // Divergence theorem against the centre of the clipped grain's box: the terms stay of the
  // grain's size however large the box is, so there is little cancellation.
  const Vec3 lo{std::max(bounds.lo.x, box.lo.x), std::max(bounds.lo.y, box.lo.y), std::max(bounds.lo.z, box.lo.z)};
  const Vec3 hi{std::min(bounds.hi.x, box.hi.x), std::min(bounds.hi.y, box.hi.y), std::min(bounds.hi.z, box.hi.z)};
  const Vec3 ref = 0.5 * (lo + hi);
  double six_volume = 0.0, double_area = 0.0;
  for (const SoupTriangle& t : soup) {
    const Vec3 a = t.v[0] - ref, b = t.v[1] - ref, c = t.v[2] - ref;
    six_volume += kern::dot(a, kern::cross(b, c));
    if (!t.cap) double_area += kern::norm(kern::cross(b - a, c - a));
  }
  m.volume = six_volume / 6.0;
  m.area = 0.5 * double_area;
  return m;
}

}  // namespace s3d

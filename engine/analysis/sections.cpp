// Exact thin sections: each grain is clipped to the box (closed, with caps), then cut by the
// plane; the cut edges of the closed chain are the grain's closed outlines in the plane.
#include "settle3d/sections.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "box_clip.h"
#include "kernels/halfspace_clip.h"
#include "pack_geometry.h"
#include "settle3d/errors.h"

namespace s3d {
namespace {

// Slack on the pixel counts of a section image (pixels): a side that is a whole number of pixels
// up to rounding gets no extra sliver column or row.
constexpr double kPixelCountSlack = 1e-9;

double coord(Vec3 p, int axis) { return axis == 0 ? p.x : axis == 1 ? p.y : p.z; }

// (u, v) of a point in the section frame (sections.h).
std::array<double, 2> frame(Vec3 p, Axis a) {
  switch (a) {
    case Axis::x: return {p.z, p.y};
    case Axis::y: return {p.x, p.z};
    case Axis::z: return {p.x, p.y};
  }
  return {0, 0};
}

}  // namespace

const char* axis_name(Axis a) { return a == Axis::x ? "x" : a == Axis::y ? "y" : "z"; }

Section cut_section(const Pack& pack, SectionPlane plane) {
  const Aabb box = pack_box(pack.scene);
  const int ax = static_cast<int>(plane.axis);
  const double lo = coord(box.lo, ax), hi = coord(box.hi, ax);
  if (!(plane.position_mm >= lo && plane.position_mm <= hi))
    throw InputError(std::string("section plane ") + axis_name(plane.axis) + " = " + std::to_string(plane.position_mm) +
                     " mm lies outside the box (" + std::to_string(lo) + " to " + std::to_string(hi) + " mm)");
  Section s;
  s.plane = plane;
  const auto flo = frame(box.lo, plane.axis), fhi = frame(box.hi, plane.axis);
  s.lo = flo;
  s.hi = fhi;
  s.rect_area_mm2 = (fhi[0] - flo[0]) * (fhi[1] - flo[1]);
  Vec3 n{};
  (ax == 0 ? n.x : ax == 1 ? n.y : n.z) = 1.0;
  const std::vector<Vec3> shifts = image_shifts(pack.scene);

  std::vector<SectionOutline> per_grain(pack.grains.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pack.grains.size()), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<Vec3> verts, shifted;
    std::vector<SoupTriangle> soup;
    for (std::size_t g = r.begin(); g != r.end(); ++g) {
      grain_vertices(pack, g, verts);
      Aabb bounds;
      for (const Vec3& v : verts) bounds.grow(v);
      SectionOutline& out = per_grain[g];
      out.grain = static_cast<std::uint32_t>(g);
      double twice_area = 0.0;
      for (const Vec3& shift : shifts) {
        const Aabb b = bounds.translated(shift);
        if (coord(b.lo, ax) > plane.position_mm || coord(b.hi, ax) < plane.position_mm || !b.overlaps(box)) continue;
        shifted.resize(verts.size());
        for (std::size_t i = 0; i < verts.size(); ++i) shifted[i] = verts[i] + shift;
        clip_to_box(shifted, pack.triangles_of(g), box, soup);
        const auto origin = frame(0.5 * (b.lo + b.hi), plane.axis);  // small terms in the area sum
        for (const SoupTriangle& t : soup) {
          const kern::ClippedTriangle c = kern::clip_triangle_halfspace(t.v[0], t.v[1], t.v[2], n, plane.position_mm);
          if (!c.cut) continue;
          // The section closes the part below the plane: its outline runs entry -> exit.
          const auto a = frame(c.entry, plane.axis), e = frame(c.exit, plane.axis);
          out.segments.push_back({a[0], a[1], e[0], e[1]});
          twice_area += (a[0] - origin[0]) * (e[1] - origin[1]) - (a[1] - origin[1]) * (e[0] - origin[0]);
        }
      }
      out.area_mm2 = 0.5 * std::fabs(twice_area);
    }
  });
  for (SectionOutline& o : per_grain) {
    if (o.segments.empty()) continue;
    s.grain_area_mm2 += o.area_mm2;
    s.outlines.push_back(std::move(o));
  }
  s.porosity = 1.0 - s.grain_area_mm2 / s.rect_area_mm2;
  return s;
}

void outline_crossings(const SectionOutline& outline, double v, std::vector<double>& u) {
  u.clear();
  for (const auto& seg : outline.segments) {
    const double v0 = seg[1], v1 = seg[3];
    if ((v0 <= v) == (v1 <= v)) continue;  // half-open: each crossing counted once
    u.push_back(seg[0] + (v - v0) / (v1 - v0) * (seg[2] - seg[0]));
  }
  std::sort(u.begin(), u.end());
}

SectionImage rasterize_section(const Section& section, double pixel_mm) {
  if (!std::isfinite(pixel_mm) || !(pixel_mm > 0.0))
    throw InputError("section image: pixel size must be a positive number of mm");
  const double wu = section.hi[0] - section.lo[0], wv = section.hi[1] - section.lo[1];
  const double cols = std::max(1.0, std::ceil(wu / pixel_mm - kPixelCountSlack)),
               rows = std::max(1.0, std::ceil(wv / pixel_mm - kPixelCountSlack));
  if (!(cols * rows <= 1e8))
    throw InputError("section image: pixel size " + std::to_string(pixel_mm) + " mm gives more than 10^8 pixels");
  SectionImage image;
  image.rows = static_cast<std::size_t>(rows);
  image.cols = static_cast<std::size_t>(cols);
  image.pixel_mm = pixel_mm;
  image.labels.assign(image.rows * image.cols, 0u);
  std::vector<double> cross;
  for (const SectionOutline& o : section.outlines) {
    double vmin = INFINITY, vmax = -INFINITY;
    for (const auto& seg : o.segments) {
      vmin = std::min({vmin, seg[1], seg[3]});
      vmax = std::max({vmax, seg[1], seg[3]});
    }
    const long r0 = std::max(0L, static_cast<long>(std::floor((vmin - section.lo[1]) / pixel_mm - 0.5)));
    const long r1 = std::min(static_cast<long>(image.rows) - 1, static_cast<long>(std::ceil((vmax - section.lo[1]) / pixel_mm)));
    for (long row = r0; row <= r1; ++row) {
      outline_crossings(o, section.lo[1] + (static_cast<double>(row) + 0.5) * pixel_mm, cross);
      for (std::size_t k = 0; k + 1 < cross.size(); k += 2) {
        // Pixel centres u_c = lo + (c + 1/2) p with cross[k] <= u_c < cross[k + 1].
        const long c0 = std::max(0L, static_cast<long>(std::ceil((cross[k] - section.lo[0]) / pixel_mm - 0.5)));
        const long c1 = std::min(static_cast<long>(image.cols) - 1,
                                 static_cast<long>(std::ceil((cross[k + 1] - section.lo[0]) / pixel_mm - 0.5)) - 1);
        for (long col = c0; col <= c1; ++col) image.labels[static_cast<std::size_t>(row) * image.cols + static_cast<std::size_t>(col)] = o.grain + 1;
      }
    }
  }
  return image;
}

}  // namespace s3d

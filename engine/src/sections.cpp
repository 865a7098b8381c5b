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
#include "png_writer.h"
#include "settle3d/errors.h"
#include "settle3d/exports.h"

namespace s3d {
namespace {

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
        clip_to_box(shifted, pack.triangles, box, soup);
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

void write_section_png(const Pack& pack, const Section& s, const std::filesystem::path& path, int width_px) {
  const double wu = s.hi[0] - s.lo[0], wv = s.hi[1] - s.lo[1];
  const double px = width_px / wu;  // pixels per mm
  const int height = std::max(1, static_cast<int>(std::lround(wv * px)));
  const int margin = 40;  // below the section, for the scale bar
  RgbImage img(width_px, height + margin);
  // Scanline fill, even-odd per grain: a pixel is inside a grain when a horizontal line through
  // its centre crosses that grain's outlines an odd number of times to its left.
  std::vector<double> cross;
  for (const SectionOutline& o : s.outlines) {
    const auto colour = to_rgb8(type_colour(pack.scene.grains[pack.grains[o.grain].kind].type));
    const std::array<std::uint8_t, 3> c{static_cast<std::uint8_t>(colour[0] * 3 / 4),
                                        static_cast<std::uint8_t>(colour[1] * 3 / 4),
                                        static_cast<std::uint8_t>(colour[2] * 3 / 4)};
    double vmin = 1e300, vmax = -1e300;
    for (const auto& seg : o.segments) {
      vmin = std::min({vmin, seg[1], seg[3]});
      vmax = std::max({vmax, seg[1], seg[3]});
    }
    const int r0 = std::max(0, static_cast<int>(std::floor((s.hi[1] - vmax) * px)));
    const int r1 = std::min(height - 1, static_cast<int>(std::ceil((s.hi[1] - vmin) * px)));
    for (int row = r0; row <= r1; ++row) {
      const double v = s.hi[1] - (row + 0.5) / px;
      cross.clear();
      for (const auto& seg : o.segments) {
        const double v0 = seg[1], v1 = seg[3];
        if ((v0 <= v) == (v1 <= v)) continue;  // half-open: each crossing counted once
        cross.push_back(seg[0] + (v - v0) / (v1 - v0) * (seg[2] - seg[0]));
      }
      std::sort(cross.begin(), cross.end());
      for (std::size_t k = 0; k + 1 < cross.size(); k += 2) {
        const int c0 = static_cast<int>(std::ceil((cross[k] - s.lo[0]) * px - 0.5));
        const int c1 = static_cast<int>(std::floor((cross[k + 1] - s.lo[0]) * px - 0.5));
        for (int col = std::max(0, c0); col <= std::min(width_px - 1, c1); ++col) img.set(col, row, c);
      }
    }
  }
  // Frame, scale bar (a round length near a fifth of the width) and the plane's label.
  const std::array<std::uint8_t, 3> black{0, 0, 0};
  img.line(0, 0, width_px - 1, 0, black);
  img.line(0, height - 1, width_px - 1, height - 1, black);
  img.line(0, 0, 0, height - 1, black);
  img.line(width_px - 1, 0, width_px - 1, height - 1, black);
  double bar = std::pow(10.0, std::floor(std::log10(wu / 5.0)));
  for (double m : {5.0, 2.0})
    if (bar * m <= wu / 4.0) {
      bar *= m;
      break;
    }
  const int bar_px = static_cast<int>(std::lround(bar * px));
  const int y = height + 12;
  img.fill_rect(10, y, 10 + bar_px, y + 6, black);
  char label[64];
  std::snprintf(label, sizeof label, "%g mm", bar);
  img.text(20 + bar_px, y - 4, label, 2, black);
  std::snprintf(label, sizeof label, "%s = %.3f mm  2d porosity %.1f %%", axis_name(s.plane.axis), s.plane.position_mm,
                100.0 * s.porosity);
  img.text(width_px - RgbImage::text_width(label, 2) - 10, y - 4, label, 2, black);
  write_png(img, path);
}

}  // namespace s3d

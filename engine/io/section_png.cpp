// Pictures of thin sections (like the paper's Fig. 11): pore space white, grains coloured by
// type, a frame, a scale bar and the plane's label. The sections themselves are the analysis's
// (analysis/sections.cpp).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "png_writer.h"
#include "settle3d/geometry_exports.h"
#include "settle3d/pictures.h"
#include "settle3d/sections.h"

namespace s3d {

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
      outline_crossings(o, s.hi[1] - (row + 0.5) / px, cross);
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

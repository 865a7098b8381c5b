// A porosity profile as a picture: position along the axis across, porosity (0 to 1) up, with
// ticks and labels in the built-in pixel font.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "png_writer.h"
#include "settle3d/pictures.h"

namespace s3d {
namespace {

// The last tick is drawn when the stepped position lies within this of the axis end, relative to
// the span: its rounding must not drop the tick at the end.
constexpr double kTickEndSlackRel = 1e-9;

// A tick within this of zero, relative to the span, is labelled 0, not as the rounding left it
// (-1.4e-17).
constexpr double kZeroLabelRel = 1e-12;

}  // namespace

void write_profile_png(const PorosityProfile& profile, const std::filesystem::path& path) {
  const int w = 900, h = 500, left = 90, right = 30, top = 30, bottom = 70;
  RgbImage img(w, h);
  const std::array<std::uint8_t, 3> black{0, 0, 0}, grey{200, 200, 200}, blue{30, 90, 200};
  const double x0 = profile.centre_mm.empty() ? 0.0 : profile.centre_mm.front() - 0.5 * profile.slab_mm;
  const double x1 = profile.centre_mm.empty() ? 1.0 : profile.centre_mm.back() + 0.5 * profile.slab_mm;
  auto px = [&](double x) { return left + static_cast<int>(std::lround((x - x0) / (x1 - x0) * (w - left - right))); };
  auto py = [&](double p) { return h - bottom - static_cast<int>(std::lround(p * (h - top - bottom))); };
  char label[48];
  for (int k = 0; k <= 10; ++k) {  // porosity grid and labels
    const int y = py(k / 10.0);
    img.line(left, y, w - right, y, k % 5 == 0 ? std::array<std::uint8_t, 3>{160, 160, 160} : grey);
    std::snprintf(label, sizeof label, "%.1f", k / 10.0);
    if (k % 2 == 0) img.text(left - RgbImage::text_width(label, 2) - 8, y - 7, label, 2, black);
  }
  const double span = x1 - x0;
  double step = std::pow(10.0, std::floor(std::log10(span / 5.0)));
  if (span / step > 10) step *= 2;
  for (double x = std::ceil(x0 / step) * step; x <= x1 + kTickEndSlackRel * span; x += step) {
    const int X = px(x);
    img.line(X, h - bottom, X, h - bottom + 6, black);
    std::snprintf(label, sizeof label, "%g", std::fabs(x) < kZeroLabelRel * span ? 0.0 : x);
    img.text(X - RgbImage::text_width(label, 2) / 2, h - bottom + 12, label, 2, black);
  }
  img.line(left, top, left, h - bottom, black);
  img.line(left, h - bottom, w - right, h - bottom, black);
  std::snprintf(label, sizeof label, "%s (mm)", axis_name(profile.axis));
  img.text((w - RgbImage::text_width(label, 2)) / 2, h - 28, label, 2, black);
  img.text(8, 8, "porosity", 2, black);
  // Layer tops: dashed red lines, labelled.
  const std::array<std::uint8_t, 3> red{200, 40, 40};
  for (std::size_t l = 0; l < profile.layer_tops_mm.size(); ++l) {
    const int X = px(profile.layer_tops_mm[l]);
    for (int y = top; y < h - bottom; y += 12) img.line(X, y, X, std::min(y + 6, h - bottom), red);
    std::snprintf(label, sizeof label, "top %zu", l + 1);
    img.text(X + 4, top + 4, label, 2, red);
  }
  for (std::size_t k = 0; k + 1 < profile.porosity.size(); ++k)
    for (int t = -1; t <= 1; ++t)  // three pixels wide
      img.line(px(profile.centre_mm[k]), py(profile.porosity[k]) + t, px(profile.centre_mm[k + 1]),
               py(profile.porosity[k + 1]) + t, blue);
  write_png(img, path);
}

}  // namespace s3d

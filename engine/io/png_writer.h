// RGB images and PNG files (libpng), for section pictures, plots and renders. Written through a
// temporary file like every output.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string_view>
#include <vector>

namespace s3d {

struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // row-major, top row first

  RgbImage(int w, int h, std::array<std::uint8_t, 3> fill = {255, 255, 255})
      : width(w), height(h), rgb(std::size_t(w) * h * 3) {
    for (std::size_t i = 0; i < rgb.size(); i += 3) {
      rgb[i] = fill[0];
      rgb[i + 1] = fill[1];
      rgb[i + 2] = fill[2];
    }
  }
  void set(int x, int y, std::array<std::uint8_t, 3> c) {
    if (x < 0 || y < 0 || x >= width || y >= height) return;
    const std::size_t i = (std::size_t(y) * width + x) * 3;
    rgb[i] = c[0];
    rgb[i + 1] = c[1];
    rgb[i + 2] = c[2];
  }
  void fill_rect(int x0, int y0, int x1, int y1, std::array<std::uint8_t, 3> c) {
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) set(x, y, c);
  }
  void line(int x0, int y0, int x1, int y1, std::array<std::uint8_t, 3> c);
  // Text in a 5x7 pixel font (digits, lower-case letters, . - % = : / and space), scaled.
  void text(int x, int y, std::string_view s, int scale, std::array<std::uint8_t, 3> c);
  static int text_width(std::string_view s, int scale) { return static_cast<int>(s.size()) * 6 * scale; }
};

std::array<std::uint8_t, 3> to_rgb8(const std::array<double, 3>& c);

void write_png(const RgbImage& image, const std::filesystem::path& path);

}  // namespace s3d

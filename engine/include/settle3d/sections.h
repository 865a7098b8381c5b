// Thin sections (paper section 12, Table 3, Fig. 11): exact cross-sections of the pack on planes
// normal to x, y or z, their 2D porosity, and pictures of them.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "settle3d/axis.h"
#include "settle3d/pack.h"

namespace s3d {

struct SectionPlane {
  Axis axis = Axis::y;
  double position_mm = 0.0;  // absolute coordinate of the plane
};

// The section's own 2D frame (u, v), v up in pictures: a plane normal to x is seen as (z, y), to
// z as (x, y), to y (a horizontal cut, seen from above) as (x, z).
struct SectionOutline {
  std::uint32_t grain = 0;
  std::vector<std::array<double, 4>> segments;  // (u0, v0, u1, v1): closed outlines, consistently directed
  double area_mm2 = 0.0;
};

struct Section {
  SectionPlane plane;
  std::array<double, 2> lo{}, hi{};  // the box face rectangle in (u, v)
  double rect_area_mm2 = 0.0;
  double grain_area_mm2 = 0.0;
  double porosity = 0.0;  // 2D: pore area / rectangle area
  std::vector<SectionOutline> outlines;
};

// Exact section of the grains inside the box (grains clipped to it; periodic images included).
// Throws InputError when the plane lies outside the box.
Section cut_section(const Pack& pack, SectionPlane plane);

const char* axis_name(Axis a);

// Where the horizontal line v = const crosses an outline, in ascending u: pairs (entry, exit)
// of the even-odd rule; a vertex on the line is counted once (half-open test).
void outline_crossings(const SectionOutline& outline, double v, std::vector<double>& u);

// The section as a label image: pixel (row, col) has its centre at
// (u, v) = (lo_u + (col + 1/2) p, lo_v + (row + 1/2) p), p = pixel_mm, row 0 at the bottom
// (v = lo_v), and holds grain id + 1 of the grain whose outline contains the centre (even-odd,
// as the pictures), 0 for pore. Throws InputError for pixel_mm <= 0 or more than 10^8 pixels.
struct SectionImage {
  std::size_t rows = 0, cols = 0;
  double pixel_mm = 0.0;
  std::vector<std::uint32_t> labels;  // row-major: labels[row * cols + col]
};
SectionImage rasterize_section(const Section& section, double pixel_mm);

}  // namespace s3d

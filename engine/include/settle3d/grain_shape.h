// Shape descriptors of settled grains and the pack's fabric (issue 10, section 3): how round,
// elongated, flat and convex each grain is, and how the long and short axes of the grains lie in
// the pack (a pack of mica plates lies flat: its short axes are near vertical).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "settle3d/pack.h"

namespace s3d {

struct GrainShape {
  // Wadell (1932) true sphericity: area of the sphere of the grain's volume over the grain's
  // area, pi^(1/3) (6 V)^(2/3) / A; 1 for a sphere, 0.806 for a cube.
  double sphericity = 0.0;
  // Principal extents, mm: the grain's span along the principal axes of its solid second-moment
  // tensor, major (L), intermediate (I), minor (S) by the tensor's eigenvalues.
  std::array<double, 3> extents_mm{};
  double elongation = 0.0;  // I / L (Zingg 1935)
  double flatness = 0.0;    // S / I
  // Volume / convex-hull volume (1 for a convex grain); empty when Qhull could not build the hull.
  std::optional<double> convexity;
  // Unit vectors of the major (long) and minor (short) axes, with y >= 0 (axes have no sense).
  std::array<double, 3> long_axis{}, short_axis{};
  double long_axis_plunge_deg = 0.0;      // angle of the long axis below the horizontal, 0..90
  double short_axis_from_vertical_deg = 0.0;  // angle of the short axis from the vertical, 0..90
};

GrainShape grain_shape(const Pack& pack, std::size_t grain);

// Fabric tensor of unit axes n: F = mean of n n^T (x, y, z); trace 1, eigenvalues 1/3 each for
// random orientations, (1, 0, 0) when all axes are parallel.
struct FabricTensor {
  std::array<std::array<double, 3>, 3> f{};
  std::array<double, 3> eigenvalues{};  // descending
  std::size_t grains = 0;
};
FabricTensor fabric_tensor(const std::vector<std::array<double, 3>>& axes);

struct ShapeStatistic {
  double mean = 0.0, sd = 0.0;  // over the grains of the group; sd 0 for a single grain
};

// One group of grains (a grain kind of the scene, or all): descriptors' means and spreads, and
// the fabric of their long and short axes.
struct ShapeGroup {
  std::string name;  // the kind's type name, or "all"
  std::size_t grains = 0;
  ShapeStatistic sphericity, elongation, flatness, convexity;
  FabricTensor long_axes, short_axes;
};

struct PackShapes {
  std::vector<GrainShape> per_grain;  // every settled grain, by id
  std::vector<ShapeGroup> groups;     // each grain kind with grains in the box, then "all"
};

// Descriptors of every grain; the groups count the grains with any volume in the box (the
// report's rule: `in_box`, from analyze()'s grain_volume_in_box).
PackShapes analyze_shapes(const Pack& pack, const std::vector<double>& grain_volume_in_box);

}  // namespace s3d

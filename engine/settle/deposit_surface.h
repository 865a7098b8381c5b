// The deposit's surface over the floor, which ends every layer below the last (docs/scenes.md,
// "Layers"; docs/pathway.md, "Where a layer ends").
//
// A grid of cells over the box's x-z extent keeps, per cell, the highest point of a settled grain
// straight above the cell's centre (the grains' upper envelope there, the floor where none lies).
// A layer ends when the surface's median reaches its top: half of the cells at or above it.
// Heights only grow as grains are added, so the count of cells at or above a level is kept as
// cells cross it (O(1) per cell a grain covers), and the rule costs no sort. The surface is a
// function of the settled grains only, not of their order: a resumed run rebuilds it exactly.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "topology.h"

namespace s3d {

class DepositSurface {
 public:
  // The box's x-z extent from (x0, z0), cells about cell_mm wide (at most 1024 along a side),
  // heights starting at floor_y. Periodic sides wrap a grain's footprint across the box.
  DepositSurface(double x0, double z0, double size_x, double size_z, double floor_y, double cell_mm, bool periodic);

  // A settled grain: its vertices (world coordinates) and its triangles. Every cell whose centre
  // lies under one of its triangles takes the triangle's height there, if higher.
  void add(std::span<const double> x, std::span<const double> y, std::span<const double> z,
           const std::vector<Triangle>& triangles);

  // The level the count of cells refers to (a layer's top); recounts the cells once.
  void set_level(double y);
  // At least this fraction of the cells at or above the level.
  bool reached(double fraction) const { return static_cast<double>(at_or_above_) >= fraction * cell_count(); }

  std::size_t cell_count() const { return heights_.size(); }
  std::size_t cells_at_or_above() const { return at_or_above_; }
  std::size_t cells_x() const { return nx_; }
  std::size_t cells_z() const { return nz_; }
  double height(std::size_t i, std::size_t k) const { return heights_[k * nx_ + i]; }

 private:
  void raise(std::size_t cell, double y) {
    double& h = heights_[cell];
    if (!(y > h)) return;
    at_or_above_ += h < level_ && y >= level_;
    h = y;
  }
  void add_triangle(const double* px, const double* py, const double* pz);

  double x0_, z0_;
  std::size_t nx_ = 1, nz_ = 1;
  double hx_ = 1.0, hz_ = 1.0;
  bool periodic_;
  double level_;
  std::size_t at_or_above_ = 0;
  std::vector<double> heights_;  // row k (z), column i (x)
};

}  // namespace s3d

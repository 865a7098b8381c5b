// The linear operators the solvers work with: a symmetric matrix on n unknowns that live on the
// cells (or faces) of a voxel grid.
//
// The finest level of every solve is matrix-free: the problem's own class applies it from the
// little it stores per unknown (neighbour indices, a label or a wall code), and tells the
// multigrid its entries row by row while the hierarchy is built. The coarser levels of the
// multigrid are sums of those entries over aggregates, stored as compressed sparse rows.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "large_page_buffer.h"
#include "vector_ops.h"

namespace s3d::solvers {

// A grid cell (i, j, k) of the voxel grid an unknown belongs to, for the geometric aggregation.
using GridCell = std::array<std::int32_t, 3>;

// y = D x - sum over the six face neighbours j of w(i, d) x_j (the seven-point operators on voxels:
// conduction, the pressure commutator); nb[d][i] is the neighbour across face d, or no_neighbour.
template <class Weight>
void apply_seven_point(std::size_t n, const Buffer<double>& diag, const std::array<Buffer<std::uint32_t>, 6>& nb,
                       const Weight& w, std::span<const double> x, std::span<double> y) {
  constexpr std::uint32_t no_neighbour = ~std::uint32_t{0};
  for_blocks(n, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      double s = diag[i] * x[i];
      for (int d = 0; d < 6; ++d) {
        const std::uint32_t j = nb[d][i];
        if (j != no_neighbour) s -= w(i, d, j) * x[j];
      }
      y[i] = s;
    }
  });
}

// The cell of voxel index v (x fastest) in a grid of `dims` cells.
inline GridCell voxel_cell(std::uint32_t v, const std::array<std::int32_t, 3>& dims) {
  const auto nx = static_cast<std::uint32_t>(dims[0]), ny = static_cast<std::uint32_t>(dims[1]);
  return {static_cast<std::int32_t>(v % nx), static_cast<std::int32_t>((v / nx) % ny), static_cast<std::int32_t>(v / (nx * ny))};
}

class LinearOperator {
 public:
  virtual ~LinearOperator() = default;
  virtual std::size_t size() const = 0;
  // y = A x (parallel inside).
  virtual void apply(std::span<const double> x, std::span<double> y) const = 0;
  virtual void diagonal(std::span<double> d) const = 0;
  // Calls f(j, a_ij) for every off-diagonal entry of row i (the multigrid's setup).
  virtual void for_each_off_diagonal(std::size_t i, const std::function<void(std::uint32_t, double)>& f) const = 0;
};

// An operator whose unknowns sit on a structured grid (dims, periodic or not along each axis):
// what the geometric aggregation needs.
class GridOperator : public LinearOperator {
 public:
  virtual GridCell cell(std::size_t i) const = 0;
  virtual std::array<std::int32_t, 3> grid_dims() const = 0;
};

// Compressed sparse rows, square, the coarse levels' storage.
struct CsrMatrix {
  std::uint32_t rows = 0;
  Buffer<std::uint64_t> row_start;  // rows + 1
  Buffer<std::uint32_t> column;
  Buffer<double> value;

  void apply(std::span<const double> x, std::span<double> y) const;
  Buffer<double> diagonal() const;
  std::size_t bytes() const {
    return row_start.size() * sizeof(std::uint64_t) + column.size() * sizeof(std::uint32_t) +
           value.size() * sizeof(double);
  }
};

}  // namespace s3d::solvers

// Multigrid for the symmetric positive (semi-)definite systems of the voxel solvers: the
// conduction (Laplace) operator, each velocity component's viscous operator and the pressure
// operator of the Stokes solver.
//
// Design, in three choices:
//  - Geometric aggregation. The unknowns of one 2 x 2 x 2 block of grid cells that are joined
//    through the operator (a nonzero coupling inside the block) form one coarse unknown; unknowns
//    of the block that are not joined (two pores either side of a grain wall one voxel thick)
//    form separate ones. So a coarse unknown never spans solid it cannot conduct through, the
//    property that makes coarse grids of a porous image work. The coarse operator is the exact
//    Galerkin product P^T A P of the piecewise-constant prolongation: a sum of fine entries,
//    never a rediscretisation, so insulating grains and no-slip walls are represented on every
//    level as they are on the image.
//  - Chebyshev smoothing (polynomial in D^-1 A): parallel, symmetric, no colouring, and the same
//    result on any thread count.
//  - The K-cycle of Notay and Vassilevski (2008, Numer. Linear Algebra Appl. 15, 123-142): on
//    each coarse level the correction is improved by up to two steps of flexible conjugate
//    gradients preconditioned by the next level. Plain aggregation's V-cycle slows as levels are
//    added; the K-cycle keeps the iteration count of the outer solver nearly flat as the image
//    grows. It makes the preconditioner (mildly) nonlinear: outer solvers are flexible (FCG,
//    FGMRES).
// The coarsest level (or one where aggregation stalls) is solved by a dense Cholesky
// factorisation.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "linear_operator.h"

namespace s3d::solvers {

struct MultigridOptions {
  int smoothing_degree = 2;          // Chebyshev polynomial degree, pre and post (2: fastest, docs/petrophysics.md)
  double smoothing_range = 12.0;     // smooths eigenvalues of D^-1 A in [lambda_max / range, lambda_max]
  std::size_t coarsest_size = 1500;  // solved directly at or below this size
  bool k_cycle = true;               // Krylov-accelerated coarse corrections (else a plain V-cycle)
  double coupling_threshold = 0.0;   // aggregate across couplings |a_ij| > threshold sqrt(a_ii a_jj)
};

struct MultigridLevelInfo {
  std::size_t unknowns = 0, nonzeros = 0;  // nonzeros: 0 for the matrix-free finest level
  double lambda_max = 0.0;                 // of D^-1 A (estimated)
};

class AggregationMultigrid {
 public:
  // The hierarchy of `fine` (which must outlive this object).
  AggregationMultigrid(const GridOperator& fine, const MultigridOptions& options = {});
  ~AggregationMultigrid();
  AggregationMultigrid(const AggregationMultigrid&) = delete;
  AggregationMultigrid& operator=(const AggregationMultigrid&) = delete;

  // z ~ A^-1 r: one cycle from z = 0. Not thread-safe (the levels keep work vectors): one call at
  // a time per object.
  void apply(std::span<const double> r, std::span<double> z) const;

  std::size_t size() const;
  const std::vector<MultigridLevelInfo>& levels() const { return info_; }
  std::size_t bytes() const;  // memory of the coarse levels, smoother data and work vectors

 private:
  struct Level;
  void cycle(std::size_t level, std::span<const double> r, std::span<double> z) const;
  void coarse_correction(std::size_t level, std::span<const double> r, std::span<double> z) const;
  // Set-up, level by level (the constructor).
  Buffer<double> diagonal_of(std::size_t l) const;
  template <class F>
  void visit_row(std::size_t l, std::size_t i, const F& f) const;
  void prepare_smoother(std::size_t l, const Buffer<double>& d);
  std::size_t aggregate(std::size_t l, const Buffer<double>& d);
  void factor_directly(std::size_t l, const Buffer<double>& d);
  std::unique_ptr<Level> galerkin_level(std::size_t l, const Buffer<double>& d, std::size_t coarse_n);
  const GridOperator& fine_;
  MultigridOptions options_;
  std::vector<std::unique_ptr<Level>> levels_;
  std::vector<MultigridLevelInfo> info_;
};

}  // namespace s3d::solvers

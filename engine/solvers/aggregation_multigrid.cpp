#include "aggregation_multigrid.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <stdexcept>

#include "vector_ops.h"

namespace s3d::solvers {

struct AggregationMultigrid::Level {
  std::size_t n = 0;
  CsrMatrix a;                       // empty on level 0 (the matrix-free fine operator)
  Buffer<double> inv_diagonal;  // smoother
  double lambda_max = 2.0;           // bound on the eigenvalues of D^-1 A
  std::vector<GridCell> block;       // each unknown's cell at this level's resolution
  // To the next level: each unknown's aggregate, and each aggregate's members (in order).
  Buffer<std::uint32_t> to_coarse;  // kNoAggregate: an isolated unknown
  Buffer<std::uint32_t> isolated;   // unknowns without couplings: z = r / a_ii
  int block_shift = 1;                   // aggregation blocks of 2^shift cells of this level
  Buffer<std::uint64_t> member_start;
  Buffer<std::uint32_t> members;
  // The coarsest level: its dense factorisation.
  std::unique_ptr<Eigen::LDLT<Eigen::MatrixXd>> direct;
  // Work vectors (one cycle at a time per hierarchy).
  mutable Buffer<double> residual, step, product, k1, k2, k3, k4, k5;
  // This level's right-hand side and correction when the level above calls it.
  mutable Buffer<double> rhs, correction;
};

namespace {

constexpr std::uint32_t kNoAggregate = 0xffffffffu;

// Union-find over the unknowns of one level, for aggregates.
struct Sets {
  Buffer<std::uint32_t> parent;
  explicit Sets(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  std::uint32_t find(std::uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void join(std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);  // the smaller index is the root: a fixed order
  }
};

}  // namespace

// Row i of level l: its diagonal entry and a visit of its off-diagonal ones.
Buffer<double> AggregationMultigrid::diagonal_of(std::size_t l) const {
  if (l == 0) {
    Buffer<double> d(fine_.size());
    fine_.diagonal(d);
    return d;
  }
  return levels_[l]->a.diagonal();
}

template <class F>
void AggregationMultigrid::visit_row(std::size_t l, std::size_t i, const F& f) const {
  if (l == 0) {
    fine_.for_each_off_diagonal(i, [&](std::uint32_t j, double v) { f(j, v); });
    return;
  }
  const CsrMatrix& a = levels_[l]->a;
  for (std::uint64_t k = a.row_start[i]; k < a.row_start[i + 1]; ++k)
    if (a.column[k] != i) f(a.column[k], a.value[k]);
}

// The smoother's data of level l: the inverse diagonal, and the Chebyshev bound (Gershgorin's,
// max_i sum_j |a_ij| / a_ii, safe for any matrix and close for these diagonally dominant ones:
// about 2 for a Laplacian); and the level's work vectors.
void AggregationMultigrid::prepare_smoother(std::size_t l, const Buffer<double>& d) {
  Level& lv = *levels_[l];
  lv.inv_diagonal.resize(lv.n);
  Buffer<double> row_bound(lv.n, 0.0);
  for_blocks(lv.n, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      if (!(d[i] > 0.0)) throw std::logic_error("multigrid: a row without a positive diagonal");
      lv.inv_diagonal[i] = 1.0 / d[i];
      double s = d[i];
      visit_row(l, i, [&](std::uint32_t, double v) { s += std::abs(v); });
      row_bound[i] = s / d[i];
    }
  });
  lv.lambda_max = *std::max_element(row_bound.begin(), row_bound.end());
  MultigridLevelInfo info;
  info.unknowns = lv.n;
  info.nonzeros = l == 0 ? 0 : lv.a.column.size();
  info.lambda_max = lv.lambda_max;
  info_.push_back(info);
  lv.residual.resize(lv.n);
  lv.step.resize(lv.n);
  lv.product.resize(lv.n);
}

// Aggregates of level l (to_coarse, isolated, block_shift); returns their number. Unknowns
// without couplings (a face in a one-voxel throat, say) are solved exactly on their own level
// and take no part in the coarser ones. Aggregates: unknowns of one 2 x 2 x 2 block joined
// through couplings inside the block; where that hardly shrinks the level (pieces of narrow
// pores, each alone in its block), blocks of 4^3, 8^3, ... cells.
std::size_t AggregationMultigrid::aggregate(std::size_t l, const Buffer<double>& d) {
  Level& lv = *levels_[l];
  std::vector<std::uint8_t> coupled(lv.n, 0);
  for_blocks(lv.n, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) visit_row(l, i, [&](std::uint32_t, double v) { coupled[i] |= v != 0.0; });
  });
  for (std::size_t i = 0; i < lv.n; ++i)
    if (!coupled[i]) lv.isolated.push_back(static_cast<std::uint32_t>(i));
  std::size_t coarse_n = 0;
  for (int shift = 1; shift <= 8; ++shift) {
    Sets sets(lv.n);
    for (std::size_t i = 0; i < lv.n; ++i) {
      const GridCell& bi = lv.block[i];
      const GridCell key{bi[0] >> shift, bi[1] >> shift, bi[2] >> shift};
      visit_row(l, i, [&](std::uint32_t j, double v) {
        const GridCell& bj = lv.block[j];
        if (j < i && GridCell{bj[0] >> shift, bj[1] >> shift, bj[2] >> shift} == key &&
            std::abs(v) > options_.coupling_threshold * std::sqrt(d[i] * d[j]))
          sets.join(static_cast<std::uint32_t>(i), j);
      });
    }
    lv.to_coarse.assign(lv.n, kNoAggregate);
    Buffer<std::uint32_t> id(lv.n, kNoAggregate);
    coarse_n = 0;
    for (std::size_t i = 0; i < lv.n; ++i) {
      if (!coupled[i]) continue;
      const std::uint32_t root = sets.find(static_cast<std::uint32_t>(i));
      if (id[root] == kNoAggregate) id[root] = static_cast<std::uint32_t>(coarse_n++);
      lv.to_coarse[i] = id[root];
    }
    lv.block_shift = shift;
    if (coarse_n * 4 < (lv.n - lv.isolated.size()) * 3) break;  // shrinks by a quarter at least
  }
  return coarse_n;
}

// The last level: a dense LDLT factorisation.
void AggregationMultigrid::factor_directly(std::size_t l, const Buffer<double>& d) {
  Level& lv = *levels_[l];
  if (lv.n > 20000) throw std::runtime_error("multigrid: aggregation stalled at " + std::to_string(lv.n) + " unknowns");
  Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(lv.n), static_cast<Eigen::Index>(lv.n));
  for (std::size_t i = 0; i < lv.n; ++i) {
    dense(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(i)) = d[i];
    visit_row(l, i, [&](std::uint32_t j, double v) { dense(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) += v; });
  }
  lv.direct = std::make_unique<Eigen::LDLT<Eigen::MatrixXd>>(dense);
  lv.to_coarse.clear();
  lv.isolated.clear();
}

// The level below l: the Galerkin product of piecewise-constant aggregation, A_c(I, J) = sum
// over i in I, j in J of a_ij. Each coarse row is summed by one task, in member and entry order.
std::unique_ptr<AggregationMultigrid::Level> AggregationMultigrid::galerkin_level(std::size_t l, const Buffer<double>& d,
                                                                                  std::size_t coarse_n) {
  Level& lv = *levels_[l];
  // Members of each aggregate, in order.
  lv.member_start.assign(coarse_n + 1, 0);
  for (std::uint32_t c : lv.to_coarse)
    if (c != kNoAggregate) ++lv.member_start[c + 1];
  std::partial_sum(lv.member_start.begin(), lv.member_start.end(), lv.member_start.begin());
  lv.members.resize(lv.n - lv.isolated.size());
  {
    Buffer<std::uint64_t> next(lv.member_start.begin(), lv.member_start.end() - 1);
    for (std::size_t i = 0; i < lv.n; ++i)
      if (lv.to_coarse[i] != kNoAggregate) lv.members[next[lv.to_coarse[i]]++] = static_cast<std::uint32_t>(i);
  }
  auto coarse = std::make_unique<Level>();
  coarse->n = coarse_n;
  coarse->block.resize(coarse_n);
  CsrMatrix& ac = coarse->a;
  ac.rows = static_cast<std::uint32_t>(coarse_n);
  std::vector<std::vector<std::pair<std::uint32_t, double>>> rows(coarse_n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, coarse_n, 256), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<std::pair<std::uint32_t, double>> entries;
    for (std::size_t c = r.begin(); c != r.end(); ++c) {
      entries.clear();
      for (std::uint64_t m = lv.member_start[c]; m < lv.member_start[c + 1]; ++m) {
        const std::uint32_t i = lv.members[m];
        entries.emplace_back(static_cast<std::uint32_t>(c), d[i]);
        visit_row(l, i, [&](std::uint32_t j, double v) { entries.emplace_back(lv.to_coarse[j], v); });  // j is coupled
      }
      std::stable_sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
      auto& row = rows[c];
      for (const auto& [col, v] : entries) {
        if (!row.empty() && row.back().first == col) row.back().second += v;
        else row.emplace_back(col, v);
      }
      const GridCell& b = lv.block[lv.members[lv.member_start[c]]];
      coarse->block[c] = {b[0] >> lv.block_shift, b[1] >> lv.block_shift, b[2] >> lv.block_shift};
    }
  });
  ac.row_start.assign(coarse_n + 1, 0);
  for (std::size_t c = 0; c < coarse_n; ++c) ac.row_start[c + 1] = ac.row_start[c] + rows[c].size();
  ac.column.resize(ac.row_start.back());
  ac.value.resize(ac.row_start.back());
  for_blocks(coarse_n, [&](std::size_t b, std::size_t e) {
    for (std::size_t c = b; c < e; ++c) {
      std::uint64_t k = ac.row_start[c];
      for (const auto& [col, v] : rows[c]) {
        ac.column[k] = col;
        ac.value[k++] = v;
      }
    }
  });
  // K-cycle work vectors on the coarse levels.
  coarse->k1.resize(coarse_n);
  coarse->k2.resize(coarse_n);
  coarse->k3.resize(coarse_n);
  coarse->k4.resize(coarse_n);
  coarse->k5.resize(coarse_n);
  coarse->rhs.resize(coarse_n);
  coarse->correction.resize(coarse_n);
  std::vector<GridCell>().swap(lv.block);
  return coarse;
}

AggregationMultigrid::AggregationMultigrid(const GridOperator& fine, const MultigridOptions& options)
    : fine_(fine), options_(options) {
  // Level 0: the fine operator's diagonal and cells.
  auto first = std::make_unique<Level>();
  first->n = fine.size();
  first->block.resize(first->n);
  for_blocks(first->n, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) first->block[i] = fine.cell(i);
  });
  levels_.push_back(std::move(first));
  for (std::size_t l = 0;; ++l) {
    const Buffer<double> d = diagonal_of(l);
    prepare_smoother(l, d);
    const std::size_t n = levels_[l]->n;
    const bool last = n <= options_.coarsest_size;
    const std::size_t coarse_n = last ? 0 : aggregate(l, d);
    // Stop where the level is small, or where aggregation no longer shrinks it much.
    if (last || coarse_n == 0 || coarse_n * 10 > n * 9) {
      factor_directly(l, d);
      break;
    }
    levels_.push_back(galerkin_level(l, d, coarse_n));
  }
}

AggregationMultigrid::~AggregationMultigrid() = default;

std::size_t AggregationMultigrid::size() const { return levels_.front()->n; }

std::size_t AggregationMultigrid::bytes() const {
  std::size_t b = 0;
  for (const auto& lv : levels_) {
    b += lv->a.bytes() + lv->inv_diagonal.size() * 8 + lv->to_coarse.size() * 4 + lv->member_start.size() * 8 +
         lv->members.size() * 4 + lv->block.size() * sizeof(GridCell);
    b += lv->isolated.size() * 4;
    b += (lv->residual.size() + lv->step.size() + lv->product.size() + lv->k1.size() + lv->k2.size() +
          lv->k3.size() + lv->k4.size() + lv->k5.size() + lv->rhs.size() + lv->correction.size()) * 8;
    if (lv->direct) b += lv->n * lv->n * 8;
  }
  return b;
}

void AggregationMultigrid::apply(std::span<const double> r, std::span<double> z) const { cycle(0, r, z); }

void AggregationMultigrid::cycle(std::size_t l, std::span<const double> r, std::span<double> z) const {
  const Level& lv = *levels_[l];
  auto multiply = [&](std::span<const double> x, std::span<double> y) {
    if (l == 0) fine_.apply(x, y);
    else lv.a.apply(x, y);
  };
  if (lv.direct) {
    Eigen::Map<const Eigen::VectorXd> rhs(r.data(), static_cast<Eigen::Index>(lv.n));
    Eigen::Map<Eigen::VectorXd>(z.data(), static_cast<Eigen::Index>(lv.n)) = lv.direct->solve(rhs);
    return;
  }
  // Chebyshev smoothing of A z = r from the z given (Saad, Iterative Methods, alg. 12.1, on D^-1 A).
  const double upper = 1.05 * lv.lambda_max, lower = upper / options_.smoothing_range;
  const double theta = 0.5 * (upper + lower), delta = 0.5 * (upper - lower), sigma = theta / delta;
  std::span<double> res(lv.residual), d(lv.step), ad(lv.product);
  auto smooth = [&](bool from_zero) {
    if (from_zero) {  // z = 0, res = r, then the first step: one pass
      for_blocks(lv.n, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
          res[i] = r[i];
          d[i] = lv.inv_diagonal[i] * r[i] / theta;
          z[i] = d[i];
        }
      });
    } else {
      multiply(z, ad);
      for_blocks(lv.n, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
          res[i] = r[i] - ad[i];
          d[i] = lv.inv_diagonal[i] * res[i] / theta;
          z[i] += d[i];
        }
      });
    }
    double rho = 1.0 / sigma;
    for (int k = 1; k < options_.smoothing_degree; ++k) {
      multiply(d, ad);
      const double rho_next = 1.0 / (2.0 * sigma - rho);
      const double a = rho_next * rho, c = 2.0 * rho_next / delta;
      for_blocks(lv.n, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
          res[i] -= ad[i];
          d[i] = a * d[i] + c * lv.inv_diagonal[i] * res[i];
          z[i] += d[i];
        }
      });
      rho = rho_next;
    }
  };
  smooth(true);
  // Residual, restricted to the aggregates (a sum over each one's members).
  multiply(z, ad);
  const Level& next = *levels_[l + 1];
  std::span<double> rc(next.rhs), zc(next.correction);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, next.n, 1024), [&](const tbb::blocked_range<std::size_t>& br) {
    for (std::size_t c = br.begin(); c != br.end(); ++c) {
      double s = 0.0;
      for (std::uint64_t m = lv.member_start[c]; m < lv.member_start[c + 1]; ++m) {
        const std::uint32_t i = lv.members[m];
        s += r[i] - ad[i];
      }
      rc[c] = s;
    }
  });
  coarse_correction(l + 1, rc, zc);
  for_blocks(lv.n, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i)
      if (lv.to_coarse[i] != kNoAggregate) z[i] += zc[lv.to_coarse[i]];
  });
  smooth(false);
  for (const std::uint32_t i : lv.isolated) z[i] = r[i] * lv.inv_diagonal[i];  // exact: decoupled rows
}

// The correction on level l for the residual r: the next cycle, or (K-cycle) up to two steps
// of flexible conjugate gradients preconditioned by it (Notay & Vassilevski 2008, alg. 2.1).
void AggregationMultigrid::coarse_correction(std::size_t l, std::span<const double> r, std::span<double> z) const {
  const Level& lv = *levels_[l];
  if (lv.direct || !options_.k_cycle) {
    cycle(l, r, z);
    return;
  }
  std::span<double> c1(lv.k1), v1(lv.k2), r2(lv.k3), c2(lv.k4), v2(lv.k5);
  cycle(l, r, c1);
  lv.a.apply(c1, v1);
  const double rho1 = dot(c1, v1), alpha1 = dot(c1, r);
  if (!(rho1 > 0.0)) {
    copy(c1, z);
    return;
  }
  for_blocks(lv.n, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) r2[i] = r[i] - alpha1 / rho1 * v1[i];
  });
  constexpr double kEnough = 0.25;  // one step when it already reduced the residual this much
  if (norm2(r2) <= kEnough * norm2(r)) {
    for_blocks(lv.n, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) z[i] = alpha1 / rho1 * c1[i];
    });
    return;
  }
  cycle(l, r2, c2);
  lv.a.apply(c2, v2);
  const double gamma = dot(c2, v1), beta = dot(c2, v2), alpha2 = dot(c2, r2);
  const double rho2 = beta - gamma * gamma / rho1;
  if (!(rho2 > 0.0)) {
    for_blocks(lv.n, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) z[i] = alpha1 / rho1 * c1[i];
    });
    return;
  }
  const double a1 = alpha1 / rho1 - gamma * alpha2 / (rho1 * rho2), a2 = alpha2 / rho2;
  for_blocks(lv.n, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) z[i] = a1 * c1[i] + a2 * c2[i];
  });
}

}  // namespace s3d::solvers

#include "krylov.h"

#include <cmath>
#include <memory>
#include <vector>

#include "settle3d/errors.h"
#include "vector_ops.h"

namespace s3d::solvers {
namespace {

void check_cancel(const SolveControl& c) {
  if (c.cancel && c.cancel->load()) throw Cancelled("the solve was cancelled");
}

// b = 0: x = 0 solves it exactly.
SolveReport zero_solution(std::span<double> x) {
  fill(x, 0.0);
  SolveReport report;
  report.converged = true;
  return report;
}

}  // namespace

SolveReport flexible_cg(const Apply& a, const Apply& m, std::span<const double> b, std::span<double> x,
                        const SolveControl& control) {
  const std::size_t n = b.size();
  Buffer<double> r(n), z(n), p(n), q(n);
  a(x, q);
  for_blocks(n, [&](std::size_t s, std::size_t e) {
    for (std::size_t i = s; i < e; ++i) r[i] = b[i] - q[i];
  });
  SolveReport report;
  const double bnorm = norm2(b);
  if (bnorm == 0.0) return zero_solution(x);
  report.relative_residual = norm2(r) / bnorm;
  if (report.relative_residual <= control.tolerance) {
    report.converged = true;
    return report;
  }
  m(r, z);
  copy(z, p);
  for (int it = 1; it <= control.max_iterations; ++it) {
    check_cancel(control);
    a(p, q);
    const double pq = dot(p, q);
    if (!(pq > 0.0)) break;  // breakdown: not positive definite on this direction
    const double alpha = dot(p, r) / pq;
    axpy(alpha, p, x);
    axpy(-alpha, q, r);
    report.iterations = it;
    report.relative_residual = norm2(r) / bnorm;
    if (control.monitor) control.monitor(it, report.relative_residual);
    if (report.relative_residual <= control.tolerance) {
      report.converged = true;
      break;
    }
    m(r, z);
    const double beta = -dot(z, q) / pq;
    xpby(z, beta, p);
  }
  // The recursion's residual drifts from the true one over many iterations: report the true one.
  a(x, q);
  report.relative_residual = std::sqrt(deterministic_sum(n, [&](std::size_t i) {
                               const double d = b[i] - q[i];
                               return d * d;
                             })) / bnorm;
  report.converged = report.relative_residual <= control.tolerance * 1.01;
  return report;
}

void flexible_cg_steps(const Apply& a, const Apply& m, std::span<const double> b, std::span<double> x, int steps,
                       FcgWorkspace& work) {
  const std::size_t n = b.size();
  for (auto* v : {&work.r, &work.z, &work.p, &work.q})
    if (v->size() != n) v->resize(n);
  std::span<double> r(work.r), z(work.z), p(work.p), q(work.q);
  fill(x, 0.0);
  copy(b, r);
  m(r, z);
  copy(z, p);
  for (int it = 1; it <= steps; ++it) {
    a(p, q);
    const double pq = dot(p, q);
    if (!(pq > 0.0)) break;  // breakdown (or b = 0): keep what there is
    const double alpha = dot(p, r) / pq;
    axpy(alpha, p, x);
    if (it == steps) break;
    axpy(-alpha, q, r);
    m(r, z);
    const double beta = -dot(z, q) / pq;
    xpby(z, beta, p);
  }
}

SolveReport fgmres(const Apply& a, const Apply& m, std::span<const double> b, std::span<double> x,
                   const SolveControl& control) {
  const std::size_t n = b.size();
  const int mr = std::max(1, control.restart);
  // Basis vectors made as the iterations need them: a solve that converges in a few iterations
  // never touches the memory of the rest.
  // Left uninitialised (each is written whole before it is read): zeroing 2 x restart vectors
  // of a 200^3 Stokes problem's size is a gigabyte of stores and page faults for nothing.
  std::vector<std::unique_ptr<double[]>> v_store, z_store;
  std::vector<std::span<double>> v, z;
  auto grow = [n](std::vector<std::unique_ptr<double[]>>& store, std::vector<std::span<double>>& spans) {
    store.emplace_back(new double[n]);
    spans.emplace_back(store.back().get(), n);
  };
  grow(v_store, v);
  Buffer<double> h((mr + 1) * mr), cs(mr), sn(mr), g(mr + 1), w(n);
  auto H = [&](int i, int j) -> double& { return h[static_cast<std::size_t>(i) * mr + j]; };
  SolveReport report;
  const double bnorm = norm2(b);
  if (bnorm == 0.0) return zero_solution(x);
  int total = 0;
  while (true) {
    // r = b - A x, the first basis vector.
    a(x, w);
    for_blocks(n, [&](std::size_t s, std::size_t e) {
      for (std::size_t i = s; i < e; ++i) v[0][i] = b[i] - w[i];
    });
    const double beta = norm2(v[0]);
    report.relative_residual = beta / bnorm;
    if (report.relative_residual <= control.tolerance) {
      report.converged = true;
      break;
    }
    if (total >= control.max_iterations) break;
    scale(1.0 / beta, v[0]);
    std::fill(g.begin(), g.end(), 0.0);
    g[0] = beta;
    int k = 0;
    for (; k < mr && total < control.max_iterations; ++k) {
      check_cancel(control);
      if (z.size() <= static_cast<std::size_t>(k)) grow(z_store, z);
      if (v.size() <= static_cast<std::size_t>(k) + 1) grow(v_store, v);
      m(v[k], z[k]);
      a(z[k], w);
      // Modified Gram-Schmidt.
      for (int i = 0; i <= k; ++i) {
        H(i, k) = dot(w, v[i]);
        axpy(-H(i, k), v[i], w);
      }
      H(k + 1, k) = norm2(w);
      if (H(k + 1, k) > 0.0) {
        for_blocks(n, [&](std::size_t s, std::size_t e) {
          for (std::size_t i = s; i < e; ++i) v[k + 1][i] = w[i] / H(k + 1, k);
        });
      } else {
        fill(v[k + 1], 0.0);  // breakdown: the estimate below is exact and the cycle ends
      }
      for (int i = 0; i < k; ++i) {  // the rotations so far
        const double t = cs[i] * H(i, k) + sn[i] * H(i + 1, k);
        H(i + 1, k) = -sn[i] * H(i, k) + cs[i] * H(i + 1, k);
        H(i, k) = t;
      }
      const double rr = std::hypot(H(k, k), H(k + 1, k));
      cs[k] = rr > 0.0 ? H(k, k) / rr : 1.0;
      sn[k] = rr > 0.0 ? H(k + 1, k) / rr : 0.0;
      H(k, k) = rr;
      H(k + 1, k) = 0.0;
      g[k + 1] = -sn[k] * g[k];
      g[k] = cs[k] * g[k];
      ++total;
      report.iterations = total;
      const double estimate = std::abs(g[k + 1]) / bnorm;
      if (control.monitor) control.monitor(total, estimate);
      if (estimate <= control.tolerance || !(rr > 0.0)) {
        ++k;
        break;
      }
    }
    // x += Z y, y from the triangular system H y = g.
    Buffer<double> y(k, 0.0);
    for (int i = k - 1; i >= 0; --i) {
      double s = g[i];
      for (int j = i + 1; j < k; ++j) s -= H(i, j) * y[j];
      y[i] = H(i, i) != 0.0 ? s / H(i, i) : 0.0;
    }
    for (int i = 0; i < k; ++i) axpy(y[i], z[i], x);
  }
  return report;
}

}  // namespace s3d::solvers

#include "deposit_surface.h"

#include <algorithm>
#include <cmath>

namespace s3d {

namespace {

// Slack on the cell count size / cell_mm (cells): a side that is a whole number of cells up to
// rounding gets no extra sliver cell.
constexpr double kCellCountSlack = 1e-9;

// A triangle whose x-z projected area is at most this, relative to its extent squared, is seen
// edge-on (a vertical face) and covers no cell centre.
constexpr double kEdgeOnAreaRel = 1e-12;

// Slack on a cell centre's barycentric weights (dimensionless): a centre on an edge two triangles
// share belongs to both instead of falling between them.
constexpr double kCentreWeightSlack = 1e-12;

std::size_t cells_along(double size, double cell_mm) {
  const double n = std::ceil(size / cell_mm - kCellCountSlack);
  return static_cast<std::size_t>(std::clamp(n, 1.0, 1024.0));
}

// Index of a cell along one axis, or npos for one outside a box with walls.
constexpr std::size_t kOutside = static_cast<std::size_t>(-1);
std::size_t wrap(long long i, std::size_t n, bool periodic) {
  const long long nn = static_cast<long long>(n);
  if (periodic) return static_cast<std::size_t>(((i % nn) + nn) % nn);
  return i < 0 || i >= nn ? kOutside : static_cast<std::size_t>(i);
}

}  // namespace

DepositSurface::DepositSurface(double x0, double z0, double size_x, double size_z, double floor_y, double cell_mm,
                               bool periodic)
    : x0_(x0), z0_(z0), periodic_(periodic), level_(floor_y) {
  nx_ = cells_along(size_x, cell_mm);
  nz_ = cells_along(size_z, cell_mm);
  hx_ = size_x / static_cast<double>(nx_);
  hz_ = size_z / static_cast<double>(nz_);
  heights_.assign(nx_ * nz_, floor_y);
  at_or_above_ = heights_.size();
}

void DepositSurface::set_level(double y) {
  level_ = y;
  at_or_above_ = static_cast<std::size_t>(std::count_if(heights_.begin(), heights_.end(), [y](double h) { return h >= y; }));
}

void DepositSurface::add(std::span<const double> x, std::span<const double> y, std::span<const double> z,
                         const std::vector<Triangle>& triangles) {
  for (const Triangle& t : triangles) {
    const double px[3] = {x[t.v[0]], x[t.v[1]], x[t.v[2]]};
    const double py[3] = {y[t.v[0]], y[t.v[1]], y[t.v[2]]};
    const double pz[3] = {z[t.v[0]], z[t.v[1]], z[t.v[2]]};
    add_triangle(px, py, pz);
  }
}

// The cell centres inside the triangle's x-z projection, each at the triangle's height there
// (barycentric weights from the projected edge functions). A triangle seen edge-on (a vertical
// face) covers no area: its neighbours carry the surface there. Both orientations are taken, so
// the envelope is the highest of the upper and lower faces above a centre, the upper one.
void DepositSurface::add_triangle(const double* px, const double* py, const double* pz) {
  const double area = (px[1] - px[0]) * (pz[2] - pz[0]) - (px[2] - px[0]) * (pz[1] - pz[0]);
  const double extent = std::max({std::fabs(px[1] - px[0]), std::fabs(px[2] - px[0]), std::fabs(pz[1] - pz[0]),
                                  std::fabs(pz[2] - pz[0])});
  if (!(std::fabs(area) > kEdgeOnAreaRel * extent * extent)) return;  // edge-on, degenerate or not finite
  const double inv = 1.0 / area;
  const double top = std::max({py[0], py[1], py[2]});
  // Cell i's centre is x0 + (i + 0.5) hx: the centres within [min, max] of the projection.
  const auto first = [](double lo, double o, double h) { return static_cast<long long>(std::ceil((lo - o) / h - 0.5)); };
  const auto last = [](double hi, double o, double h) { return static_cast<long long>(std::floor((hi - o) / h - 0.5)); };
  long long i0 = first(std::min({px[0], px[1], px[2]}), x0_, hx_);
  long long i1 = last(std::max({px[0], px[1], px[2]}), x0_, hx_);
  long long k0 = first(std::min({pz[0], pz[1], pz[2]}), z0_, hz_);
  long long k1 = last(std::max({pz[0], pz[1], pz[2]}), z0_, hz_);
  // Walls: the cells inside the box; periodic sides: one period at most (each cell once).
  const long long nx = static_cast<long long>(nx_), nz = static_cast<long long>(nz_);
  if (periodic_) {
    i1 = std::min(i1, i0 + nx - 1);
    k1 = std::min(k1, k0 + nz - 1);
  } else {
    i0 = std::max(i0, 0LL);
    i1 = std::min(i1, nx - 1);
    k0 = std::max(k0, 0LL);
    k1 = std::min(k1, nz - 1);
  }
  // A centre on a shared edge belongs to both triangles (a small tolerance keeps it from
  // falling between them); the height is clamped to the triangle's own.
  const double tol = -kCentreWeightSlack;
  for (long long k = k0; k <= k1; ++k) {
    const std::size_t row = wrap(k, nz_, periodic_);
    if (row == kOutside) continue;
    const double cz = z0_ + (static_cast<double>(k) + 0.5) * hz_;
    for (long long i = i0; i <= i1; ++i) {
      const std::size_t col = wrap(i, nx_, periodic_);
      if (col == kOutside) continue;
      const double cx = x0_ + (static_cast<double>(i) + 0.5) * hx_;
      const double w1 = ((cx - px[0]) * (pz[2] - pz[0]) - (px[2] - px[0]) * (cz - pz[0])) * inv;
      const double w2 = ((px[1] - px[0]) * (cz - pz[0]) - (cx - px[0]) * (pz[1] - pz[0])) * inv;
      const double w0 = 1.0 - w1 - w2;
      if (w0 < tol || w1 < tol || w2 < tol) continue;
      raise(row * nx_ + col, std::min(top, w0 * py[0] + w1 * py[1] + w2 * py[2]));
    }
  }
}

}  // namespace s3d

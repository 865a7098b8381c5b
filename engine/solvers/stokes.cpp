#include "stokes.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "linear_operator.h"
#include "settle3d/errors.h"
#include "vector_ops.h"

namespace s3d::solvers {
namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

using Coord = std::array<std::int64_t, 3>;

// Where the unknowns are. Face (a, c) is the face below cell c along a: between cells c - e_a
// and c. Its grid has the cells' dims, one more along the flow axis when the inlet and outlet
// faces are unknowns (walls, symmetry).
struct Layout {
  std::array<std::int64_t, 3> n{};  // cells
  std::array<std::array<std::int64_t, 3>, 3> face_dims{};
  bool periodic = true;
  int axis = 0;
  FlowBoundary boundary = FlowBoundary::periodic;

  std::uint64_t cell_index(const Coord& c) const { return static_cast<std::uint64_t>(c[0] + n[0] * (c[1] + n[1] * c[2])); }
  std::uint64_t face_index(int a, const Coord& c) const {
    const auto& d = face_dims[a];
    return static_cast<std::uint64_t>(c[0] + d[0] * (c[1] + d[1] * c[2]));
  }
  Coord face_coord(int a, std::uint64_t f) const {
    const auto& d = face_dims[a];
    return {static_cast<std::int64_t>(f % d[0]), static_cast<std::int64_t>((f / d[0]) % d[1]),
            static_cast<std::int64_t>(f / (d[0] * d[1]))};
  }
  // Periodic wrap of a cell coordinate; false when it leaves a non-periodic image.
  bool wrap(Coord& c) const {
    for (int d = 0; d < 3; ++d) {
      if (c[d] >= 0 && c[d] < n[d]) continue;
      if (!periodic) return false;
      c[d] = (c[d] % n[d] + n[d]) % n[d];
    }
    return true;
  }
};

// The viscous operator of all three components (one block each, not coupled): y = D x - sum of
// couplings. A coupling is -1 along the component's own axis and -w across it, where w is 1/2 on
// the inlet and outlet planes (their half control volumes) and 1 elsewhere.
class VelocityOperator final : public GridOperator {
 public:
  std::array<std::int32_t, 3> dims{};  // for the aggregation: the largest face grid
  Buffer<std::uint32_t> face;     // unknown -> face index in its component's grid
  std::array<std::uint32_t, 4> first{};  // unknowns of component a: [first[a], first[a + 1])
  std::array<Buffer<std::uint32_t>, 6> nb;  // -x, +x, -y, +y, -z, +z (kNone: no coupling)
  Buffer<double> diag;
  std::vector<std::uint8_t> half;      // on the inlet or outlet plane
  const Layout* layout = nullptr;

  int component(std::size_t i) const { return i < first[1] ? 0 : i < first[2] ? 1 : 2; }
  std::size_t size() const override { return face.size(); }
  void apply(std::span<const double> x, std::span<double> y) const override {
    for (int a = 0; a < 3; ++a) {
      const std::size_t b0 = first[a], n = first[a + 1] - first[a];
      for_blocks(n, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b0 + b; i < b0 + e; ++i) {
          const double w = half[i] ? 0.5 : 1.0;
          double along = 0.0, across = 0.0;
          for (int d = 0; d < 6; ++d) {
            const std::uint32_t j = nb[d][i];
            const double v = j != kNone ? x[j] : 0.0;
            if (d / 2 == a) along += v;
            else across += v;
          }
          y[i] = diag[i] * x[i] - along - w * across;
        }
      });
    }
  }
  void diagonal(std::span<double> d) const override { copy(diag, d); }
  void for_each_off_diagonal(std::size_t i, const std::function<void(std::uint32_t, double)>& f) const override {
    const int a = component(i);
    const double w = half[i] ? 0.5 : 1.0;
    for (int d = 0; d < 6; ++d)
      if (nb[d][i] != kNone) f(nb[d][i], d / 2 == a ? -1.0 : -w);
  }
  GridCell cell(std::size_t i) const override {
    const Coord c = layout->face_coord(component(i), face[i]);
    return {static_cast<std::int32_t>(c[0]), static_cast<std::int32_t>(c[1]), static_cast<std::int32_t>(c[2])};
  }
  std::array<std::int32_t, 3> grid_dims() const override { return dims; }
  std::size_t bytes() const { return face.size() * (4 + 24 + 8 + 1); }
};

// The pressure side: each pressure unknown's six faces (lower x, upper x, lower y, ...), the
// pressure across each, and L = B D^-1 B^T, the weighted pressure Laplacian of the commutator.
class PressureOperator final : public GridOperator {
 public:
  std::array<std::int32_t, 3> dims{};
  Buffer<std::uint32_t> voxel;
  std::array<Buffer<std::uint32_t>, 6> face;  // velocity unknown, kNone: a wall
  std::array<Buffer<std::uint32_t>, 6> nb;    // pressure unknown across that face, kNone: fixed (0)
  Buffer<double> inv_d;                       // per velocity unknown, 1 / A_ii
  Buffer<double> diag;

  std::size_t size() const override { return voxel.size(); }
  void apply(std::span<const double> x, std::span<double> y) const override {
    apply_seven_point(size(), diag, nb, [&](std::size_t i, int d, std::uint32_t) { return inv_d[face[d][i]]; }, x, y);
  }
  void diagonal(std::span<double> d) const override { copy(diag, d); }
  void for_each_off_diagonal(std::size_t i, const std::function<void(std::uint32_t, double)>& f) const override {
    for (int d = 0; d < 6; ++d)
      if (nb[d][i] != kNone) f(nb[d][i], -inv_d[face[d][i]]);
  }
  GridCell cell(std::size_t i) const override { return voxel_cell(voxel[i], dims); }
  std::array<std::int32_t, 3> grid_dims() const override { return dims; }
  std::size_t bytes() const { return voxel.size() * (4 + 48 + 48 + 8); }
};

const char* axis_letter(int axis) { return axis == 0 ? "x" : axis == 1 ? "y" : "z"; }

// The MAC discretisation of one solve: pressures in the pore voxels of spanning clusters,
// velocities on the faces between open cells, their stencils, and B^T (the pressure gradient on
// each face) and B (minus the divergence in each cell). Built in place by the functions below, in
// order; not copied (the velocity operator points at the layout).
struct MacSystem {
  Layout L;
  std::vector<std::uint8_t> kept;            // per voxel: a pore voxel of a spanning cluster
  Buffer<std::uint32_t> pid;                 // per voxel: its pressure unknown, kNone: fixed or solid
  std::array<Buffer<std::uint32_t>, 3> fid;  // per face of each component: its velocity unknown
  Buffer<std::uint32_t> lo_p, hi_p;          // per velocity unknown: the pressures below and above
  VelocityOperator velocity;
  PressureOperator pressure;

  MacSystem() = default;
  MacSystem(const MacSystem&) = delete;
  MacSystem& operator=(const MacSystem&) = delete;

  std::size_t nu() const { return velocity.face.size(); }
  std::size_t np() const { return pressure.voxel.size(); }
  // Whether a cell (maybe outside the image) is open to flow: a kept pore voxel, or the
  // reservoir beyond the inlet and outlet faces.
  bool open_cell(Coord c) const {
    const int axis = L.axis;
    if (!L.periodic && (c[axis] < 0 || c[axis] >= L.n[axis])) {
      for (int d = 0; d < 3; ++d)
        if (d != axis && (c[d] < 0 || c[d] >= L.n[d])) return false;
      return true;
    }
    if (!L.wrap(c)) return false;
    return kept[L.cell_index(c)] != 0;
  }
  std::uint32_t pressure_id(Coord c) const {  // kNone: fixed (reservoir, pinned) or solid
    if (!L.wrap(c)) return kNone;
    return pid[L.cell_index(c)];
  }
  std::uint32_t face_id(int a, Coord c) const {  // kNone: closed or outside
    const auto& fd = L.face_dims[a];
    for (int d = 0; d < 3; ++d) {
      if (c[d] >= 0 && c[d] < fd[d]) continue;
      if (!L.periodic) return kNone;
      c[d] = (c[d] % fd[d] + fd[d]) % fd[d];
    }
    return fid[a][L.face_index(a, c)];
  }
  void gradient(std::span<const double> p, std::span<double> g) const {
    for_blocks(nu(), [&](std::size_t b, std::size_t e) {
      for (std::size_t f = b; f < e; ++f)
        g[f] = (hi_p[f] != kNone ? p[hi_p[f]] : 0.0) - (lo_p[f] != kNone ? p[lo_p[f]] : 0.0);
    });
  }
  void divergence(std::span<const double> u, std::span<double> q) const {
    for_blocks(np(), [&](std::size_t b, std::size_t e) {
      for (std::size_t p = b; p < e; ++p) {
        double s = 0.0;
        for (int a = 0; a < 3; ++a) {
          const std::uint32_t lower = pressure.face[2 * a][p], upper = pressure.face[2 * a + 1][p];
          if (lower != kNone) s += u[lower];
          if (upper != kNone) s -= u[upper];
        }
        q[p] = s;
      }
    });
  }
};

// Pressure unknowns: pore voxels of spanning clusters; with periodic boundaries the first voxel
// of each is fixed at 0 (the pressure is otherwise defined up to a constant per cluster).
void number_pressures(MacSystem& s, const VoxelClusters& clusters, std::uint64_t voxels, StokesResult& result) {
  const Layout& L = s.L;
  const int axis = L.axis;
  s.kept.assign(voxels, 0);
  s.pid.assign(voxels, kNone);
  s.pressure.dims = {static_cast<std::int32_t>(L.n[0]), static_cast<std::int32_t>(L.n[1]),
                     static_cast<std::int32_t>(L.n[2])};
  std::uint64_t excluded = 0, flowing = 0;
  std::vector<std::uint8_t> pinned(clusters.size.size(), !L.periodic);
  for (std::uint64_t v = 0; v < voxels; ++v) {
    const std::uint32_t c = clusters.label[v];
    if (!c) continue;
    if (!clusters.spans[c - 1][axis]) {
      ++excluded;
      continue;
    }
    s.kept[v] = 1;
    ++flowing;
    if (!pinned[c - 1]) {
      pinned[c - 1] = 1;
      continue;
    }
    s.pid[v] = static_cast<std::uint32_t>(s.pressure.voxel.size());
    s.pressure.voxel.push_back(static_cast<std::uint32_t>(v));
  }
  result.flowing_fraction = static_cast<double>(flowing) / static_cast<double>(voxels);
  result.excluded_fraction = static_cast<double>(excluded) / static_cast<double>(voxels);
  if (flowing == 0)
    throw InputError(std::string("stokes: no pore path spans the image along ") + axis_letter(axis) +
                     (L.periodic ? " (around the periodic image)" : " (from the inlet face to the outlet face)"));
}

// Velocity unknowns: faces with both cells open, inlet and outlet faces of open cells; the
// lateral boundary faces (walls, symmetry) are closed.
void number_velocities(MacSystem& s) {
  const Layout& L = s.L;
  VelocityOperator& velocity = s.velocity;
  velocity.layout = &s.L;
  for (int a = 0; a < 3; ++a) {
    velocity.first[a] = static_cast<std::uint32_t>(velocity.face.size());
    const auto& fd = L.face_dims[a];
    s.fid[a].assign(static_cast<std::size_t>(fd[0] * fd[1] * fd[2]), kNone);
    for (std::int64_t k = 0; k < fd[2]; ++k)
      for (std::int64_t j = 0; j < fd[1]; ++j)
        for (std::int64_t i = 0; i < fd[0]; ++i) {
          const Coord c{i, j, k};
          if (!L.periodic && a != L.axis && c[a] == 0) continue;  // lateral boundary: a wall
          Coord below = c;
          below[a] -= 1;
          if (!s.open_cell(below) || !s.open_cell(c)) continue;
          s.fid[a][L.face_index(a, c)] = static_cast<std::uint32_t>(velocity.face.size());
          velocity.face.push_back(static_cast<std::uint32_t>(L.face_index(a, c)));
          s.lo_p.push_back(s.pressure_id(below));
          s.hi_p.push_back(s.pressure_id(c));
        }
  }
  velocity.first[3] = static_cast<std::uint32_t>(velocity.face.size());
  for (int d = 0; d < 3; ++d)
    velocity.dims[d] = static_cast<std::int32_t>(std::max({L.face_dims[0][d], L.face_dims[1][d], L.face_dims[2][d]}));
}

// The viscous stencil of each velocity unknown (see the header for the wall rules).
void velocity_stencil(MacSystem& s) {
  const Layout& L = s.L;
  const int axis = L.axis;
  VelocityOperator& velocity = s.velocity;
  const std::size_t nu = s.nu();
  velocity.diag.assign(nu, 0.0);
  velocity.half.assign(nu, 0);
  for (auto& v : velocity.nb) v.assign(nu, kNone);
  for (int a = 0; a < 3; ++a) {
    const std::size_t b0 = velocity.first[a], count = velocity.first[a + 1] - velocity.first[a];
    for_blocks(count, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b0 + b; i < b0 + e; ++i) {
        const Coord c = L.face_coord(a, velocity.face[i]);
        const bool plane = !L.periodic && a == axis && (c[a] == 0 || c[a] == L.n[a]);
        velocity.half[i] = plane;
        const double w = plane ? 0.5 : 1.0;
        double diag = 0.0;
        for (int d = 0; d < 3; ++d)
          for (int sg = -1; sg <= 1; sg += 2) {
            Coord c2 = c;
            c2[d] += sg;
            const int slot = 2 * d + (sg > 0);
            if (d == a) {
              // Along the component: the next face, a wall point one voxel away when closed; the
              // inlet and outlet planes have no normal flux beyond them.
              if (plane && (c2[a] < 0 || c2[a] > L.n[a])) continue;
              const std::uint32_t j = s.face_id(a, c2);
              diag += 1.0;
              if (j != kNone) velocity.nb[slot][i] = j;
              continue;
            }
            // Across it: the image's lateral boundary (non-periodic), an open face, or a closed
            // one: a ghost (-u) when both its cells are solid, a wall point (0) when one is.
            if (!L.periodic && (c2[d] < 0 || c2[d] >= L.n[d])) {
              // A lateral face of the image: with walls a no-slip wall half a voxel away (ghost
              // -u); with symmetry a mirror (ghost u, nothing added). Beyond the inlet and outlet
              // planes a mirror too: no shear across them.
              if (d != axis && L.boundary == FlowBoundary::walls) diag += 2.0 * w;
              continue;
            }
            const std::uint32_t j = s.face_id(a, c2);
            if (j != kNone) {
              velocity.nb[slot][i] = j;
              diag += w;
              continue;
            }
            Coord below = c2;
            below[a] -= 1;
            // On the inlet and outlet planes the half control volume lies inside the image: the
            // neighbour's image-side cell decides (solid: the wall runs along the half volume,
            // half a voxel away), not the reservoir beyond.
            const bool both_solid =
                plane ? !s.open_cell(c[a] == 0 ? c2 : below) : !s.open_cell(below) && !s.open_cell(c2);
            diag += both_solid ? 2.0 * w : w;
          }
        velocity.diag[i] = diag;
      }
    });
  }
}

// The pressure side: each pressure unknown's faces, the pressures across them, and the
// commutator's L = B D^-1 B^T.
void pressure_stencil(MacSystem& s) {
  const Layout& L = s.L;
  PressureOperator& pressure = s.pressure;
  const std::size_t nu = s.nu(), np = s.np();
  pressure.inv_d.resize(nu);
  for_blocks(nu, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) pressure.inv_d[i] = 1.0 / s.velocity.diag[i];
  });
  for (auto& v : pressure.face) v.assign(np, kNone);
  for (auto& v : pressure.nb) v.assign(np, kNone);
  pressure.diag.assign(np, 0.0);
  for_blocks(np, [&](std::size_t b, std::size_t e) {
    for (std::size_t p = b; p < e; ++p) {
      const std::uint64_t v = pressure.voxel[p];
      const Coord c{static_cast<std::int64_t>(v % L.n[0]), static_cast<std::int64_t>((v / L.n[0]) % L.n[1]),
                    static_cast<std::int64_t>(v / (L.n[0] * L.n[1]))};
      double diag = 0.0;
      for (int a = 0; a < 3; ++a)
        for (int sd = 0; sd < 2; ++sd) {
          Coord fc = c;
          fc[a] += sd;  // lower face: c; upper face: c + e_a
          const std::uint32_t f = s.face_id(a, fc);
          if (f == kNone) continue;
          pressure.face[2 * a + sd][p] = f;
          diag += pressure.inv_d[f];
          const std::uint32_t other = sd == 0 ? s.lo_p[f] : s.hi_p[f];
          pressure.nb[2 * a + sd][p] = other;
        }
      pressure.diag[p] = diag;
    }
  });
}

// Darcy: the mean velocity over the image per unit body force, or the flux per unit pressure
// drop through the inlet and outlet faces.
void darcy(const MacSystem& s, std::span<const double> x, std::uint64_t voxels, StokesResult& result) {
  const Layout& L = s.L;
  const int axis = L.axis;
  const VelocityOperator& velocity = s.velocity;
  const double all = static_cast<double>(voxels);
  for (int a = 0; a < 3; ++a) {
    const std::size_t b0 = velocity.first[a];
    result.mean_velocity[a] =
        deterministic_sum(velocity.first[a + 1] - b0, [&](std::size_t i) { return x[b0 + i]; }) / all;
  }
  if (L.periodic) {
    result.permeability = result.mean_velocity[axis];
    return;
  }
  const std::size_t b0 = velocity.first[axis];
  auto plane_flux = [&](std::int64_t at) {
    return deterministic_sum(velocity.first[axis + 1] - b0, [&](std::size_t i) {
      return L.face_coord(axis, velocity.face[b0 + i])[axis] == at ? x[b0 + i] : 0.0;
    });
  };
  result.inlet_flux = plane_flux(0);
  result.outlet_flux = plane_flux(L.n[axis]);
  const double area = all / static_cast<double>(L.n[axis]);
  result.permeability = 0.5 * (result.inlet_flux + result.outlet_flux) * static_cast<double>(L.n[axis]) / area;
}

// The velocity at the voxel centres (the mean of the two faces of each component) and the pressure.
void keep_fields(const MacSystem& s, std::span<const double> x, std::uint64_t voxels, StokesResult& result) {
  const Layout& L = s.L;
  const std::size_t nu = s.nu();
  result.velocity.assign(3 * voxels, 0.0f);
  result.pressure.assign(voxels, 0.0f);
  for_blocks(voxels, [&](std::size_t b, std::size_t e) {
    for (std::size_t v = b; v < e; ++v) {
      if (!s.kept[v]) continue;
      const Coord c{static_cast<std::int64_t>(v % L.n[0]), static_cast<std::int64_t>((v / L.n[0]) % L.n[1]),
                    static_cast<std::int64_t>(v / (L.n[0] * L.n[1]))};
      for (int a = 0; a < 3; ++a) {
        Coord up = c;
        up[a] += 1;
        const std::uint32_t lower = s.face_id(a, c), upper = s.face_id(a, up);
        const double ul = lower != kNone ? x[lower] : 0.0, uu = upper != kNone ? x[upper] : 0.0;
        result.velocity[3 * v + a] = static_cast<float>(0.5 * (ul + uu));
      }
      if (s.pid[v] != kNone) result.pressure[v] = static_cast<float>(x[nu + s.pid[v]]);
    }
  });
}

}  // namespace

StokesResult solve_stokes(const VoxelGrid& in, const std::vector<std::uint8_t>& pore, int axis,
                          FlowBoundary boundary, const SolveControl& control, const StokesOptions& options,
                          bool keep_fields_too) {
  const MultigridOptions& multigrid = options.multigrid;
  const auto setup_start = Clock::now();
  if (in.voxels() >= kNone / 4) throw InputError("stokes: an image of 2^30 voxels or more is too large for one solve");
  MacSystem sys;
  Layout& L = sys.L;
  L.periodic = boundary == FlowBoundary::periodic;
  L.axis = axis;
  L.boundary = boundary;
  for (int d = 0; d < 3; ++d) L.n[d] = in.dims[d];
  for (int a = 0; a < 3; ++a) {
    L.face_dims[a] = L.n;
    if (!L.periodic && a == axis) L.face_dims[a][a] += 1;
  }
  VoxelGrid grid = in;
  grid.periodic = {L.periodic, L.periodic, L.periodic};
  const VoxelClusters clusters = find_clusters(grid, pore);
  const std::uint64_t voxels = grid.voxels();

  StokesResult result;
  result.axis = axis;
  number_pressures(sys, clusters, voxels, result);
  number_velocities(sys);
  const std::size_t nu = sys.nu(), np = sys.np();
  result.velocity_unknowns = nu;
  result.pressure_unknowns = np;
  velocity_stencil(sys);
  pressure_stencil(sys);
  const VelocityOperator& velocity = sys.velocity;
  const PressureOperator& pressure = sys.pressure;

  const AggregationMultigrid velocity_mg(velocity, multigrid);
  const AggregationMultigrid pressure_mg(pressure, multigrid);
  result.velocity_levels = velocity_mg.levels();
  result.pressure_levels = pressure_mg.levels();

  // The saddle-point operator on (u, p) and its block-triangular preconditioner.
  const std::size_t n = nu + np;
  Buffer<double> work_u(nu), work_u2(nu), work_p(np), work_p2(np);
  auto saddle = [&](std::span<const double> x, std::span<double> y) {
    const auto u = x.first(nu), p = x.subspan(nu);
    auto yu = y.first(nu), yp = y.subspan(nu);
    velocity.apply(u, yu);
    sys.gradient(p, work_u);
    axpy(1.0, work_u, yu);
    sys.divergence(u, yp);
  };
  // Each inner solve: a few steps of flexible CG preconditioned by the multigrid cycle (one cycle
  // alone is a good preconditioner for CG but a poorly scaled approximate inverse; the commutator
  // applies L^-1 twice, so its error counts twice).
  FcgWorkspace velocity_work, pressure_work;
  auto inner_solve = [&](const GridOperator& op, const AggregationMultigrid& mg, int steps, std::span<const double> r,
                         std::span<double> z) {
    if (steps <= 1) {
      mg.apply(r, z);
      return;
    }
    flexible_cg_steps([&](std::span<const double> a, std::span<double> y) { op.apply(a, y); },
                      [&](std::span<const double> a, std::span<double> y) { mg.apply(a, y); }, r, z, steps,
                      &op == &velocity ? velocity_work : pressure_work);
  };
  auto solve_velocity = [&](std::span<const double> r, std::span<double> z) {
    inner_solve(velocity, velocity_mg, options.velocity_steps, r, z);
  };
  auto solve_pressure = [&](std::span<const double> r, std::span<double> z) {
    inner_solve(pressure, pressure_mg, options.pressure_steps, r, z);
  };
  auto precondition = [&](std::span<const double> r, std::span<double> z) {
    const auto ru = r.first(nu), rp = r.subspan(nu);
    auto zu = z.first(nu), zp = z.subspan(nu);
    // p = -S^-1 r_p, S^-1 ~ L^-1 (B D^-1 A D^-1 B^T) L^-1.
    solve_pressure(rp, work_p);
    sys.gradient(work_p, work_u);
    for_blocks(nu, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) work_u[i] *= pressure.inv_d[i];
    });
    velocity.apply(work_u, work_u2);
    for_blocks(nu, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) work_u2[i] *= pressure.inv_d[i];
    });
    sys.divergence(work_u2, work_p2);
    solve_pressure(work_p2, zp);
    scale(-1.0, zp);
    // u = A^-1 (r_u - B^T p).
    sys.gradient(zp, work_u);
    for_blocks(nu, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) work_u2[i] = ru[i] - work_u[i];
    });
    solve_velocity(work_u2, zu);
  };

  // Forcing: a unit body force on the faces of the flow component (periodic), or the unit
  // pressure on the inlet plane (walls, symmetry: A u + p_above - p_inlet = 0).
  Buffer<double> rhs(n, 0.0), x(n, 0.0);
  for (std::size_t i = velocity.first[axis]; i < velocity.first[axis + 1]; ++i) {
    const Coord c = L.face_coord(axis, velocity.face[i]);
    if (L.periodic || c[axis] == 0) rhs[i] = 1.0;
  }
  result.setup_seconds = seconds_since(setup_start);
  const auto solve_start = Clock::now();
  result.solve = fgmres(saddle, precondition, rhs, x, control);
  result.solve_seconds = seconds_since(solve_start);
  result.bytes = velocity.bytes() + pressure.bytes() + velocity_mg.bytes() + pressure_mg.bytes() +
                 (sys.lo_p.size() + sys.hi_p.size()) * 4 + (work_u.size() * 2 + work_p.size() * 2) * 8 +
                 n * 8 * (3 + 2 * static_cast<std::size_t>(std::min(control.restart, std::max(1, result.solve.iterations))));
  darcy(sys, x, voxels, result);
  if (keep_fields_too) keep_fields(sys, x, voxels, result);
  return result;
}

}  // namespace s3d::solvers

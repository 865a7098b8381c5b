#include "conduction.h"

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

// The finite-volume operator on the conducting voxels: neighbour indices (kNone across an
// insulating face, the box's side, or towards a pinned voxel), each unknown's phase, the
// face conductances by phase pair and the diagonal.
class ConductionOperator final : public GridOperator {
 public:
  std::array<std::int32_t, 3> dims{};
  Buffer<std::uint32_t> voxel;                 // unknown -> voxel index
  std::array<Buffer<std::uint32_t>, 6> nb;     // -x, +x, -y, +y, -z, +z
  std::vector<std::uint8_t> phase;
  Buffer<double> diag;
  Buffer<double> table;                        // face conductance, [p * phases + q]
  std::size_t phases = 0;

  std::size_t size() const override { return voxel.size(); }
  double g(std::size_t i, std::uint32_t j) const { return table[phase[i] * phases + phase[j]]; }
  void apply(std::span<const double> x, std::span<double> y) const override {
    apply_seven_point(size(), diag, nb, [&](std::size_t i, int, std::uint32_t j) { return g(i, j); }, x, y);
  }
  void diagonal(std::span<double> d) const override { copy(diag, d); }
  void for_each_off_diagonal(std::size_t i, const std::function<void(std::uint32_t, double)>& f) const override {
    for (int d = 0; d < 6; ++d)
      if (nb[d][i] != kNone) f(nb[d][i], -g(i, nb[d][i]));
  }
  GridCell cell(std::size_t i) const override { return voxel_cell(voxel[i], dims); }
  std::array<std::int32_t, 3> grid_dims() const override { return dims; }
  std::size_t bytes() const {
    return voxel.size() * (4 + 6 * 4 + 1 + 8) + table.size() * 8;
  }
};

const char* axis_letter(int axis) { return axis == 0 ? "x" : axis == 1 ? "y" : "z"; }

// Unknowns: voxels of spanning clusters, in voxel order (unknown[v], kNone for the others). With
// periodic boundaries the first voxel of each kept cluster is pinned, psi = 0 there.
std::vector<std::uint8_t> number_unknowns(const VoxelClusters& clusters, int axis, bool periodic,
                                          std::uint64_t voxels, ConductionOperator& op,
                                          Buffer<std::uint32_t>& unknown, ConductionResult& result) {
  unknown.assign(voxels, kNone);
  std::uint64_t excluded = 0;
  for (std::uint64_t v = 0; v < voxels; ++v) {
    const std::uint32_t c = clusters.label[v];
    if (c == 0) continue;
    if (!clusters.spans[c - 1][axis]) {
      ++excluded;
      continue;
    }
    unknown[v] = static_cast<std::uint32_t>(op.voxel.size());
    op.voxel.push_back(static_cast<std::uint32_t>(v));
  }
  const std::size_t n = op.voxel.size();
  const double all = static_cast<double>(voxels);
  result.unknowns = n;
  result.conducting_fraction = static_cast<double>(n) / all;
  result.excluded_fraction = static_cast<double>(excluded) / all;
  if (n == 0)
    throw InputError(std::string("conduction: nothing conducts from face to face along ") + axis_letter(axis) +
                     " (no connected path of conducting voxels" + (periodic ? " around the periodic image" : "") + ")");
  std::vector<std::uint8_t> pinned(n, 0);
  if (periodic) {
    std::vector<std::uint8_t> seen(clusters.size.size(), 0);
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t c = clusters.label[op.voxel[i]] - 1;
      if (!seen[c]) pinned[i] = seen[c] = 1;
    }
  }
  return pinned;
}

// The stencils (face conductances, harmonic by phase pair) and the right-hand side: the unit
// potential drop between the Dirichlet faces (walls), or the unit mean gradient (periodic).
void assemble(const ConductionProblem& problem, const VoxelGrid& grid, int axis, bool periodic,
              const Buffer<std::uint32_t>& unknown, const std::vector<std::uint8_t>& pinned, ConductionOperator& op,
              Buffer<double>& rhs) {
  const std::size_t n = op.voxel.size(), phases = op.phases;
  op.phase.resize(n);
  op.diag.assign(n, 0.0);
  for (auto& a : op.nb) a.assign(n, kNone);
  rhs.assign(n, 0.0);
  const std::array<std::uint64_t, 3> stride{1, grid.dims[0], std::uint64_t{grid.dims[0]} * grid.dims[1]};
  for_blocks(n, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) op.phase[i] = problem.phase[op.voxel[i]];
  });
  for_blocks(n, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      const std::uint64_t v = op.voxel[i];
      const double si = problem.conductivity[op.phase[i]];
      double diag = 0.0;
      for (int d = 0; d < 3; ++d) {
        const std::uint64_t c = (v / stride[d]) % grid.dims[d];
        for (int side = 0; side < 2; ++side) {
          const bool at_edge = side == 0 ? c == 0 : c + 1 == grid.dims[d];
          std::uint32_t j = kNone;
          if (!at_edge) j = unknown[side == 0 ? v - stride[d] : v + stride[d]];
          else if (periodic) j = unknown[side == 0 ? v + stride[d] * (grid.dims[d] - 1) : v - stride[d] * (grid.dims[d] - 1)];
          else if (d == axis) {
            // A Dirichlet face half a voxel away: conductance 2 s_i; phi = 1 (low) or 0 (high).
            diag += 2.0 * si;
            if (side == 0) rhs[i] += 2.0 * si;
          }
          if (j == kNone || j == i) continue;  // (a periodic axis one voxel long: a face to itself)
          const double gij = op.table[op.phase[i] * phases + problem.phase[op.voxel[j]]];
          if (gij == 0.0) continue;
          diag += gij;
          if (periodic && d == axis) rhs[i] += side == 0 ? gij : -gij;  // b_i = g(i, i-a) - g(i, i+a)
          if (!pinned[i] && !pinned[j]) op.nb[2 * d + side][i] = j;
        }
      }
      op.diag[i] = diag;
    }
  });
  for (std::size_t i = 0; i < n; ++i)
    if (pinned[i]) {
      op.diag[i] = 1.0;
      rhs[i] = 0.0;
    }
}

// Currents from the solution, each face once (towards +d), summed in voxel order. The pinned
// voxels lost their couplings in the operator's lists, not in the voxel map used here; their
// potential is 0 in x.
void currents(const ConductionProblem& problem, const VoxelGrid& grid, int axis, bool periodic,
              const Buffer<std::uint32_t>& unknown, const ConductionOperator& op, std::span<const double> x,
              ConductionResult& result) {
  const std::size_t n = op.voxel.size();
  const std::array<std::uint64_t, 3> stride{1, grid.dims[0], std::uint64_t{grid.dims[0]} * grid.dims[1]};
  const double volume = static_cast<double>(grid.voxels());
  for (int d = 0; d < 3; ++d) {
    if (!periodic && d != axis) continue;
    const double unit = d == axis ? 1.0 : 0.0;
    const double sum = deterministic_sum(n, [&](std::size_t i) {
      const std::uint64_t v = op.voxel[i];
      const std::uint64_t c = (v / stride[d]) % grid.dims[d];
      if (!periodic) return c == 0 ? 2.0 * problem.conductivity[op.phase[i]] * (1.0 - x[i]) : 0.0;  // inlet face
      const std::uint64_t w = c + 1 == grid.dims[d] ? v - stride[d] * (grid.dims[d] - 1) : v + stride[d];
      const std::uint32_t j = unknown[w];
      if (j == kNone) return 0.0;
      return op.g(i, j) * (unit + x[i] - x[j]);
    });
    // Periodic: mean current density per unit gradient. Walls: the inlet current I gives
    // I / (area) / (1 / length) with area n_b n_c and length n_a voxels.
    result.current[d] = periodic ? sum / volume : sum * grid.dims[d] * grid.dims[d] / volume;
  }
  result.conductivity = result.current[axis];
}

}  // namespace

ConductionResult solve_conduction(const ConductionProblem& problem, int axis, Boundary boundary,
                                  const SolveControl& control, const MultigridOptions& multigrid,
                                  bool keep_potential) {
  const auto setup_start = Clock::now();
  const VoxelGrid& in = problem.grid;
  if (in.voxels() >= kNone) throw InputError("conduction: an image of 2^32 voxels or more is too large for one solve");
  VoxelGrid grid = in;
  const bool periodic = boundary == Boundary::periodic;
  grid.periodic = {periodic, periodic, periodic};
  const std::size_t phases = problem.conductivity.size();
  std::vector<std::uint8_t> conducts(grid.voxels());
  for_blocks(grid.voxels(), [&](std::size_t b, std::size_t e) {
    for (std::size_t v = b; v < e; ++v) conducts[v] = problem.conductivity.at(problem.phase[v]) > 0.0;
  });
  const VoxelClusters clusters = find_clusters(grid, conducts);
  std::vector<std::uint8_t>().swap(conducts);

  ConductionResult result;
  result.axis = axis;
  ConductionOperator op;
  op.dims = {static_cast<std::int32_t>(grid.dims[0]), static_cast<std::int32_t>(grid.dims[1]),
             static_cast<std::int32_t>(grid.dims[2])};
  op.phases = phases;
  op.table.resize(phases * phases);
  for (std::size_t p = 0; p < phases; ++p)
    for (std::size_t q = 0; q < phases; ++q)
      op.table[p * phases + q] = face_conductance(problem.conductivity[p], problem.conductivity[q]);
  Buffer<std::uint32_t> unknown;
  const std::vector<std::uint8_t> pinned = number_unknowns(clusters, axis, periodic, grid.voxels(), op, unknown, result);
  const std::size_t n = op.voxel.size();
  Buffer<double> rhs;
  assemble(problem, grid, axis, periodic, unknown, pinned, op, rhs);

  const AggregationMultigrid mg(op, multigrid);
  result.levels = mg.levels();
  result.setup_seconds = seconds_since(setup_start);
  Buffer<double> x(n, 0.0);
  const auto solve_start = Clock::now();
  result.solve = flexible_cg([&](std::span<const double> a, std::span<double> y) { op.apply(a, y); },
                             [&](std::span<const double> r, std::span<double> z) { mg.apply(r, z); }, rhs, x, control);
  result.solve_seconds = seconds_since(solve_start);
  result.bytes = op.bytes() + mg.bytes() + n * 8 * 6;
  currents(problem, grid, axis, periodic, unknown, op, x, result);
  if (keep_potential) {
    result.potential.assign(grid.voxels(), std::numeric_limits<double>::quiet_NaN());
    for (std::size_t i = 0; i < n; ++i) result.potential[op.voxel[i]] = x[i];
  }
  return result;
}

}  // namespace s3d::solvers

// The elastic stiffness tensor across MPI processes through hypre (settle3d/distributed.h): the
// shared-memory solver's discretisation (engine/solvers/elasticity.h), element for element — one
// trilinear hexahedron per voxel, the same element matrices (mean-dilatation for fluid-like
// phases), the fluctuation u~ = u - E x zero on every boundary node (kinematic), six unit
// strains — assembled as one sparse matrix and solved by conjugate gradients on BoomerAMG for
// systems (three displacement components per node), the set-up shared by the six load cases.
//
// Each rank owns the interior node planes z0 <= z < z1 (node planes 0 and nz are boundary:
// no unknowns) and the element planes just below them (the last rank also the top one); rank 0
// finds the load-bearing clusters and sends each rank the element phases of its planes with two
// of halo each side. Unknowns: the active interior nodes (touched by a load-bearing element),
// plane by plane and row by row, x, y, z of a node together.
#include <HYPRE.h>
#include <HYPRE_parcsr_ls.h>
#include <mpi.h>
#include <sys/resource.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "elasticity.h"
#include "hypre_objects.h"
#include "settle3d/distributed.h"
#include "settle3d/errors.h"
#include "voxel_clusters.h"

namespace s3d {
namespace {

using hypre::local_data;
using hypre::Matrix;
using hypre::Vector;
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

constexpr int kGo = 1, kAbort = 0;

// u = E x for the unit strain of load case c (Voigt xx, yy, zz, yz, xz, xy; engineering shear,
// so a shear case's tensor strain is 1/2).
std::array<double, 3> imposed(int c, double x, double y, double z) {
  switch (c) {
    case 0: return {x, 0.0, 0.0};
    case 1: return {0.0, y, 0.0};
    case 2: return {0.0, 0.0, z};
    case 3: return {0.0, 0.5 * z, 0.5 * y};
    case 4: return {0.5 * z, 0.0, 0.5 * x};
    default: return {0.5 * y, 0.5 * x, 0.0};
  }
}

// The element phases (0: none; p + 1: phase p) of planes lo <= z < hi, and the active-node
// numbering of the node planes a rank sees.
struct Slab {
  std::int64_t nx = 0, ny = 0, nz = 0;
  std::int64_t lo = 0, hi = 0;  // element planes held
  std::vector<std::uint8_t> element;
  std::uint8_t at(std::int64_t i, std::int64_t j, std::int64_t k) const {
    if (i < 0 || j < 0 || k < 0 || i >= nx || j >= ny || k >= nz) return 0;
    if (k < lo || k >= hi) throw std::logic_error("distributed elasticity: an element outside the rank's halo was asked for");
    return element[static_cast<std::size_t>(i + nx * (j + ny * (k - lo)))];
  }
  // An unknown node: interior, and corner of a load-bearing element.
  bool active(std::int64_t i, std::int64_t j, std::int64_t k) const {
    if (i <= 0 || j <= 0 || k <= 0 || i >= nx || j >= ny || k >= nz) return false;
    for (int e = 0; e < 8; ++e)
      if (at(i - 1 + (e & 1), j - 1 + ((e >> 1) & 1), k - 1 + ((e >> 2) & 1))) return true;
    return false;
  }
};

std::vector<solvers::ElasticPhase> phases_of(const ElasticSolveRequest& q) {
  std::vector<solvers::ElasticPhase> phases;
  for (const auto& m : q.moduli) phases.push_back({m[0], m[1]});
  return phases;
}

}  // namespace

void distributed_elasticity_abort() {
  int status = kAbort;
  MPI_Bcast(&status, 1, MPI_INT, 0, MPI_COMM_WORLD);
}

namespace {

// Rank 0: the load-bearing clusters (solid voxels face-connected to all six faces, as the
// shared-memory solver's kinematic case), or a refusal every rank hears: InputError on rank 0,
// false on the others.
bool load_bearing_on_rank0(const ElasticSolveRequest* request, int rank, int ranks, MPI_Comm comm,
                           std::vector<std::uint8_t>& element_all, double (&fractions)[2]) {
  std::string refusal;
  if (rank == 0) {
    const ElasticSolveRequest& q = *request;
    if (q.periodic) refusal = "elastic: settle3d-mpi solves the kinematic boundary only (--boundary walls or symmetry)";
    else if (q.dims[2] < 2 || static_cast<std::int64_t>(q.dims[2]) - 1 < ranks)
      refusal = "elastic: " + std::to_string(q.dims[2]) + " voxels along z are too few planes for " + std::to_string(ranks) +
                " processes (each needs one interior node plane)";
    else {
      try {
        solvers::LoadBearingElements bearing =
            solvers::load_bearing_elements({q.dims, {false, false, false}}, *q.phase, phases_of(q), false);
        element_all = std::move(bearing.element);
        fractions[0] = bearing.solid_fraction;
        fractions[1] = bearing.load_bearing_fraction;
      } catch (const InputError& e) {
        refusal = e.what();
      }
    }
  }
  int status = rank == 0 && refusal.empty() ? kGo : kAbort;
  MPI_Bcast(&status, 1, MPI_INT, 0, comm);
  if (status == kAbort && rank == 0) throw InputError(refusal);
  return status != kAbort;
}

// The problem's size, phases and solver settings, from rank 0; per element phase (index p + 1)
// the element matrix and the Lame constants.
struct ElasticSetup {
  long long dims[3] = {0, 0, 0};
  int max_iterations = 0;
  double tolerance = 0.0;
  std::vector<std::array<double, 576>> unit;
  std::vector<std::array<double, 2>> lame;
};

ElasticSetup broadcast_setup(const ElasticSolveRequest* request, int rank, MPI_Comm comm, double (&fractions)[2]) {
  ElasticSetup e;
  int phase_count = 0;
  if (rank == 0) {
    for (int d = 0; d < 3; ++d) e.dims[d] = request->dims[d];
    phase_count = static_cast<int>(request->moduli.size());
    e.max_iterations = request->max_iterations;
    e.tolerance = request->tolerance;
  }
  MPI_Bcast(e.dims, 3, MPI_LONG_LONG, 0, comm);
  MPI_Bcast(&phase_count, 1, MPI_INT, 0, comm);
  MPI_Bcast(&e.max_iterations, 1, MPI_INT, 0, comm);
  MPI_Bcast(&e.tolerance, 1, MPI_DOUBLE, 0, comm);
  MPI_Bcast(fractions, 2, MPI_DOUBLE, 0, comm);
  std::vector<double> moduli(2 * static_cast<std::size_t>(phase_count));
  if (rank == 0)
    for (int p = 0; p < phase_count; ++p) {
      moduli[2 * p] = request->moduli[p][0];
      moduli[2 * p + 1] = request->moduli[p][1];
    }
  MPI_Bcast(moduli.data(), 2 * phase_count, MPI_DOUBLE, 0, comm);
  e.unit.resize(phase_count + 1);
  e.lame.assign(phase_count + 1, {0.0, 0.0});
  for (int p = 0; p < phase_count; ++p) {
    const solvers::ElasticPhase ph{moduli[2 * p], moduli[2 * p + 1]};
    const double lambda = ph.bulk - 2.0 * ph.shear / 3.0, mu = ph.shear;
    e.unit[p + 1] = solvers::unit_element_stiffness(lambda, mu, solvers::is_fluid_like(ph));
    e.lame[p + 1] = {lambda, mu};
  }
  return e;
}

// The node planes each rank owns (first_plane[r] .. first_plane[r + 1]), and its slab of element
// planes (two of halo each side), sent by rank 0.
Slab scatter_slab(const ElasticSetup& e, std::vector<std::uint8_t>& element_all, const std::vector<std::int64_t>& first_plane,
                  int rank, int ranks, MPI_Comm comm) {
  Slab s;
  s.nx = e.dims[0];
  s.ny = e.dims[1];
  s.nz = e.dims[2];
  const std::int64_t plane = s.nx * s.ny;
  auto slab_of = [&](int r, std::int64_t& lo, std::int64_t& hi) {
    lo = std::max<std::int64_t>(0, first_plane[r] - 3);
    hi = std::min<std::int64_t>(s.nz, first_plane[r + 1] + 2);
  };
  slab_of(rank, s.lo, s.hi);
  s.element.resize(static_cast<std::size_t>((s.hi - s.lo) * plane));
  if (rank == 0) {
    for (int r = 1; r < ranks; ++r) {
      std::int64_t lo = 0, hi = 0;
      slab_of(r, lo, hi);
      MPI_Send(element_all.data() + lo * plane, static_cast<int>((hi - lo) * plane), MPI_UNSIGNED_CHAR, r, 11, comm);
    }
    std::copy_n(element_all.begin() + s.lo * plane, s.element.size(), s.element.begin());
    std::vector<std::uint8_t>().swap(element_all);
  } else {
    MPI_Recv(s.element.data(), static_cast<int>(s.element.size()), MPI_UNSIGNED_CHAR, 0, 11, comm, MPI_STATUS_IGNORE);
  }
  return s;
}

// Per node plane the rank sees, the active nodes' positions; each plane's first node number from
// every rank's counts of its own planes (z0 <= k < z1).
struct NodeNumbering {
  const Slab& s;
  std::int64_t see_lo = 0, see_hi = 0;
  std::vector<std::vector<int>> position;
  std::vector<long long> count, base;
  long long total = 0;

  NodeNumbering(const Slab& slab, std::int64_t z0, std::int64_t z1, MPI_Comm comm) : s(slab) {
    see_lo = std::max<std::int64_t>(1, z0 - 1);
    see_hi = std::min<std::int64_t>(s.nz, z1 + 1);
    position.resize(static_cast<std::size_t>(see_hi - see_lo));
    std::vector<long long> own_count(static_cast<std::size_t>(s.nz + 1), 0);
    count.resize(static_cast<std::size_t>(s.nz + 1));
    const std::int64_t node_plane = (s.nx + 1) * (s.ny + 1);
    for (std::int64_t k = see_lo; k < see_hi; ++k) {
      auto& map = position[static_cast<std::size_t>(k - see_lo)];
      map.assign(static_cast<std::size_t>(node_plane), -1);
      int q = 0;
      for (std::int64_t j = 1; j < s.ny; ++j)
        for (std::int64_t i = 1; i < s.nx; ++i)
          if (s.active(i, j, k)) map[static_cast<std::size_t>(i + (s.nx + 1) * j)] = q++;
      if (k >= z0 && k < z1) own_count[static_cast<std::size_t>(k)] = q;
    }
    MPI_Allreduce(own_count.data(), count.data(), static_cast<int>(count.size()), MPI_LONG_LONG, MPI_SUM, comm);
    base.assign(static_cast<std::size_t>(s.nz + 1), 0);
    for (std::int64_t k = 1; k <= s.nz; ++k) base[k] = base[k - 1] + count[k - 1];
    total = base[s.nz] + count[s.nz];
  }
  // -1: not an unknown (a boundary or inactive node).
  long long operator()(std::int64_t i, std::int64_t j, std::int64_t k) const {
    if (k <= 0 || k >= s.nz || i <= 0 || j <= 0 || i >= s.nx || j >= s.ny) return -1;
    if (k < see_lo || k >= see_hi) throw std::logic_error("distributed elasticity: a node outside the rank's halo was asked for");
    const int q = position[static_cast<std::size_t>(k - see_lo)][static_cast<std::size_t>(i + (s.nx + 1) * j)];
    return q < 0 ? -1 : base[k] + q;
  }
};

// Rows: per active node of planes z0 .. z1, the 27 neighbours' 3 x 3 blocks summed over its (up
// to) eight elements; the six loads f = -K E x, per row from row0.
void stiffness_rows(const Slab& s, const NodeNumbering& node_number, const ElasticSetup& setup, std::int64_t z0,
                    std::int64_t z1, long long row0, Matrix& K, std::vector<std::array<double, 6>>& load) {
  const auto& unit = setup.unit;
  std::vector<HYPRE_BigInt> cols;
  std::vector<HYPRE_Complex> vals;
  for (std::int64_t k = z0; k < z1; ++k)
    for (std::int64_t j = 1; j < s.ny; ++j)
      for (std::int64_t i = 1; i < s.nx; ++i) {
        const long long me = node_number(i, j, k);
        if (me < 0) continue;
        std::array<std::array<double, 9>, 27> block{};
        std::array<std::array<double, 6>, 3> f{};
        for (int e = 0; e < 8; ++e) {
          const std::int64_t ei = i - 1 + (e & 1), ej = j - 1 + ((e >> 1) & 1), ek = k - 1 + ((e >> 2) & 1);
          const std::uint8_t ph = s.at(ei, ej, ek);
          if (!ph) continue;
          const std::array<double, 576>& ke = unit[ph];
          const int a = static_cast<int>((i - ei) + 2 * (j - ej) + 4 * (k - ek));  // this node's corner
          for (int b = 0; b < 8; ++b) {
            const std::int64_t bi = ei + (b & 1), bj = ej + ((b >> 1) & 1), bk = ek + ((b >> 2) & 1);
            const int nb = static_cast<int>((bi - i + 1) + 3 * (bj - j + 1) + 9 * (bk - k + 1));
            for (int c = 0; c < 3; ++c)
              for (int d = 0; d < 3; ++d) block[nb][3 * c + d] += ke[(3 * a + c) * 24 + 3 * b + d];
            for (int lc = 0; lc < 6; ++lc) {
              const std::array<double, 3> u = imposed(lc, static_cast<double>(bi), static_cast<double>(bj), static_cast<double>(bk));
              for (int c = 0; c < 3; ++c)
                for (int d = 0; d < 3; ++d) f[c][lc] -= ke[(3 * a + c) * 24 + 3 * b + d] * u[d];
            }
          }
        }
        for (int c = 0; c < 3; ++c) {
          cols.clear();
          vals.clear();
          for (int nb = 0; nb < 27; ++nb) {
            const long long other = node_number(i - 1 + nb % 3, j - 1 + (nb / 3) % 3, k - 1 + nb / 9);
            if (other < 0) continue;
            for (int d = 0; d < 3; ++d) {
              cols.push_back(static_cast<HYPRE_BigInt>(3 * other + d));
              vals.push_back(block[nb][3 * c + d]);
            }
          }
          K.add_row(3 * me + c, cols, vals);
          load[static_cast<std::size_t>(3 * me + c - row0)] = f[c];
        }
      }
}

// The case's mean stress over the elements this rank holds (e_lo <= k < e_hi), summed over all
// ranks: the stiffness column of the case. `fluctuation` gives u~ at a node.
template <class Fluctuation>
std::array<double, 6> mean_stress(const Slab& s, const ElasticSetup& es, int lc, std::int64_t e_lo, std::int64_t e_hi,
                                  const Fluctuation& fluctuation, MPI_Comm comm) {
  const auto& lame = es.lame;
  std::array<double, 6> sum{};
  for (std::int64_t k = e_lo; k < e_hi; ++k)
    for (std::int64_t j = 0; j < s.ny; ++j)
      for (std::int64_t i = 0; i < s.nx; ++i) {
        const std::uint8_t ph = s.at(i, j, k);
        if (!ph) continue;
        // Strain at the element's centre (its mean): E + B_centre u~.
        std::array<double, 6> e{};
        e[lc] = 1.0;
        for (int corner = 0; corner < 8; ++corner) {
          const int cx = corner & 1, cy = (corner >> 1) & 1, cz = (corner >> 2) & 1;
          const double gx = (cx ? 0.25 : -0.25), gy = (cy ? 0.25 : -0.25), gz = (cz ? 0.25 : -0.25);
          const double ux = fluctuation(i + cx, j + cy, k + cz, 0), uy = fluctuation(i + cx, j + cy, k + cz, 1),
                       uz = fluctuation(i + cx, j + cy, k + cz, 2);
          e[0] += gx * ux;
          e[1] += gy * uy;
          e[2] += gz * uz;
          e[3] += gz * uy + gy * uz;
          e[4] += gz * ux + gx * uz;
          e[5] += gy * ux + gx * uy;
        }
        const double lambda = lame[ph][0], mu = lame[ph][1], trace = e[0] + e[1] + e[2];
        for (int t = 0; t < 3; ++t) sum[t] += lambda * trace + 2.0 * mu * e[t];
        for (int t = 3; t < 6; ++t) sum[t] += mu * e[t];
      }
  std::array<double, 6> total{};
  MPI_Allreduce(sum.data(), total.data(), 6, MPI_DOUBLE, MPI_SUM, comm);
  return total;
}

// Conjugate gradients on BoomerAMG for systems.
void make_solver(const ElasticSetup& e, MPI_Comm comm, HYPRE_Solver& amg, HYPRE_Solver& pcg) {
  HYPRE_BoomerAMGCreate(&amg);
  HYPRE_BoomerAMGSetPrintLevel(amg, 0);
  HYPRE_BoomerAMGSetTol(amg, 0.0);
  HYPRE_BoomerAMGSetMaxIter(amg, 1);
  HYPRE_BoomerAMGSetNumFunctions(amg, 3);  // x, y, z of a node interleaved: systems AMG
  HYPRE_BoomerAMGSetCoarsenType(amg, 10);  // HMIS
  HYPRE_BoomerAMGSetInterpType(amg, 6);    // extended+i
  // Aggressive coarsening on the first level and at most 2 interpolation entries per row: the
  // 81-entry rows of the fine level make the hierarchy heavy otherwise. On a 40^3 cemented
  // image, 2 processes, 1e-6: 13-14 iterations per case and 0.8 + 3.5 s, against 9 and 1.7 +
  // 6.6 s with neither (docs/petrophysics.md, "Larger images").
  HYPRE_BoomerAMGSetAggNumLevels(amg, 1);
  HYPRE_BoomerAMGSetPMaxElmts(amg, 2);
  HYPRE_BoomerAMGSetStrongThreshold(amg, 0.5);
  HYPRE_BoomerAMGSetRelaxType(amg, 8);  // l1-scaled symmetric Gauss-Seidel: symmetric, for CG
  HYPRE_ParCSRPCGCreate(comm, &pcg);
  HYPRE_ParCSRPCGSetTol(pcg, e.tolerance);
  HYPRE_ParCSRPCGSetMaxIter(pcg, e.max_iterations);
  HYPRE_ParCSRPCGSetTwoNorm(pcg, 1);
  HYPRE_ParCSRPCGSetPrintLevel(pcg, 0);
  HYPRE_ParCSRPCGSetPrecond(pcg, HYPRE_BoomerAMGSolve, HYPRE_BoomerAMGSetup, amg);
}

}  // namespace

std::optional<ElasticSolveAnswer> distributed_elasticity(const ElasticSolveRequest* request) {
  MPI_Comm comm = MPI_COMM_WORLD;
  int rank = 0, ranks = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &ranks);
  const auto setup_start = Clock::now();
  std::vector<std::uint8_t> element_all;
  double fractions[2] = {0.0, 0.0};  // solid, load-bearing of the solid
  if (!load_bearing_on_rank0(request, rank, ranks, comm, element_all, fractions)) return std::nullopt;
  const ElasticSetup setup = broadcast_setup(request, rank, comm, fractions);
  std::vector<std::int64_t> first_plane(ranks + 1);
  for (int r = 0; r <= ranks; ++r) first_plane[r] = 1 + (setup.dims[2] - 1) * r / ranks;
  const std::int64_t z0 = first_plane[rank], z1 = first_plane[rank + 1];
  const Slab s = scatter_slab(setup, element_all, first_plane, rank, ranks, comm);
  const NodeNumbering node_number(s, z0, z1, comm);
  const long long row0 = 3 * node_number.base[z0], row1 = 3 * node_number.base[z1];
  ElasticSolveAnswer answer;
  answer.unknowns = static_cast<std::size_t>(3 * node_number.total);
  answer.solid_fraction = fractions[0];
  answer.load_bearing_fraction = fractions[1];
  answer.solver = "elastic (" + std::to_string(ranks) + " MPI process" + (ranks > 1 ? "es" : "") + ", hypre)";

  Matrix K(comm, row0, row1, row0, row1);
  std::vector<std::array<double, 6>> load(static_cast<std::size_t>(row1 - row0));
  stiffness_rows(s, node_number, setup, z0, z1, row0, K, load);
  K.assemble();
  Vector rhs(comm, row0, row1), sol(comm, row0, row1);
  HYPRE_Solver amg = nullptr, pcg = nullptr;
  make_solver(setup, comm, amg, pcg);
  double* b = local_data(rhs.par);
  for (long long r = 0; r < row1 - row0; ++r) b[r] = load[static_cast<std::size_t>(r)][0];
  HYPRE_ParVectorSetConstantValues(sol.par, 0.0);
  HYPRE_ParCSRPCGSetup(pcg, K.par, rhs.par, sol.par);
  answer.setup_seconds = seconds_since(setup_start);

  // Each case: solve, then its mean stress over the elements this rank holds (those just below
  // its node planes; the last rank also the top plane), with the node plane below them from the
  // rank beneath.
  const auto solve_start = Clock::now();
  const std::int64_t e_lo = z0 - 1, e_hi = rank + 1 == ranks ? s.nz : z1 - 1;
  const long long below_count = 3 * node_number.count[static_cast<std::size_t>(z0 - 1)];
  const long long last_count = 3 * node_number.count[static_cast<std::size_t>(z1 - 1)];
  std::vector<double> below(static_cast<std::size_t>(below_count));
  for (int lc = 0; lc < 6; ++lc) {
    for (long long r = 0; r < row1 - row0; ++r) b[r] = load[static_cast<std::size_t>(r)][lc];
    HYPRE_ParVectorSetConstantValues(sol.par, 0.0);
    HYPRE_ParCSRPCGSolve(pcg, K.par, rhs.par, sol.par);
    HYPRE_Int iterations = 0;
    HYPRE_Real residual = 0.0;
    HYPRE_ParCSRPCGGetNumIterations(pcg, &iterations);
    HYPRE_ParCSRPCGGetFinalRelativeResidualNorm(pcg, &residual);
    answer.iterations[lc] = iterations;
    answer.relative_residual[lc] = residual;
    answer.converged[lc] = residual <= setup.tolerance;
    const double* u = local_data(sol.par);
    // The rank beneath sends its last plane; rank 0's plane below is the boundary.
    MPI_Request req[2];
    int pending = 0;
    if (rank + 1 < ranks)
      MPI_Isend(u + (row1 - row0 - last_count), static_cast<int>(last_count), MPI_DOUBLE, rank + 1, 12, comm, &req[pending++]);
    if (rank > 0) MPI_Irecv(below.data(), static_cast<int>(below_count), MPI_DOUBLE, rank - 1, 12, comm, &req[pending++]);
    MPI_Waitall(pending, req, MPI_STATUSES_IGNORE);
    auto fluctuation = [&](std::int64_t i, std::int64_t j, std::int64_t k, int d) -> double {
      const long long n = node_number(i, j, k);
      if (n < 0) return 0.0;
      if (k == z0 - 1) return below[static_cast<std::size_t>(3 * (n - node_number.base[k]) + d)];
      return u[3 * n + d - row0];
    };
    const std::array<double, 6> total = mean_stress(s, setup, lc, e_lo, e_hi, fluctuation, comm);
    const double voxels = static_cast<double>(s.nx * s.ny * s.nz);
    for (int t = 0; t < 6; ++t) answer.stiffness[t][lc] = total[t] / voxels;
  }
  answer.solve_seconds = seconds_since(solve_start);
  HYPRE_ParCSRPCGDestroy(pcg);
  HYPRE_BoomerAMGDestroy(amg);

  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const double peak_mb = static_cast<double>(usage.ru_maxrss) * 1024.0 / 1e6;
  MPI_Allreduce(&peak_mb, &answer.memory_mb, 1, MPI_DOUBLE, MPI_SUM, comm);
  return answer;
}

}  // namespace s3d

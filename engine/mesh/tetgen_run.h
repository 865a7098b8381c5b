// TetGen, run on a PLC in a child process (engine/mesh's one contact with TetGen besides the
// exact predicates): the switches settle3d uses and accepts, the run with its time limit and
// captured output, and the exact tetrahedron volume. Internal to engine/mesh.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "geometry.h"
#include "tetgen_poly.h"

namespace s3d {

// TetGen's result, as plain arrays.
struct TetMesh {
  std::vector<double> points;  // x, y, z
  std::vector<int> tets;       // 4 node indices (from 0) per tetrahedron
  std::vector<double> region;  // region attribute per tetrahedron
};

// TetGen stopped at its time limit: an attempt that failed like the others, but one the other
// merge radii would repeat (the quality refinement works on the same features).
struct TetgenTimeout : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The switches of a run: settle3d's defaults (exact_boundary: the cleaned surfaces kept as they
// are, -Y with quality refinement; else the Steiner fallback) plus the user's `extra`, checked.
// Throws InputError for switches that are not allowed or cannot be met.
std::string tetgen_switches(const std::string& extra, bool exact_boundary = true);

// Tetrahedralises `plc` (region points with attributes; volume bounds none) with `switches` in a
// child process. Throws TetgenTimeout after time_limit_s (> 0; 0: no limit), std::runtime_error
// when TetGen fails, asserts or crashes, with TetGen's last lines in the message.
TetMesh tetrahedralize_isolated(const std::string& switches, const PolyComplex& plc, double time_limit_s);

// TetGen's relative coplanarity tolerance -T by default (1e-8 of the bounding box).
inline constexpr double kTetgenTolerance = 1e-8;

// Volume of tetrahedron a, b, c, d, positive for TetGen's output order, by TetGen's exact
// orientation predicate; set_up_exact_volumes(extent of the meshed box) first.
void set_up_exact_volumes(Vec3 extent);
double exact_tet_volume(const double* a, const double* b, const double* c, const double* d);

}  // namespace s3d

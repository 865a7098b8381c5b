// Tetrahedral mesh of a pack (paper section 13): the clean-up the paper did by hand, automated,
// then TetGen. Grains touch in points; merging nearby nodes turns those point contacts into small
// face contacts, so the tetrahedra there are not degenerate.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <functional>
#include <string>
#include <vector>

#include "settle3d/pack.h"

namespace s3d {

struct MeshOptions {
  // Nodes of different grains closer than this are merged (mm). <= 0: 2 % of the smallest
  // grain's sieve diameter, and should that fail, 1.5 %, 3 % and 1 % (MeshResult says which).
  double merge_radius_mm = 0.0;
  // Extra TetGen switches appended to the defaults (e.g. "a0.001" for a volume bound).
  std::string tetgen_switches;
  // How the cleaned surfaces go to TetGen: exact keeps them as they are (-Y, with the quality
  // bound -q1.414); steiner lets TetGen split them with Steiner points (no -Y, no -q), which
  // meshes PLCs whose segments -Y cannot recover; auto tries exact at every radius first, then
  // steiner at the first radius (MeshResult::boundary_steiner says which was used).
  enum class Surfaces { automatic, exact, steiner } surfaces = Surfaces::automatic;
  // Called at the start of each stage (clean-up, TetGen, checks) with a one-line description;
  // meshing a pack of thousands of grains takes minutes.
  std::function<void(const std::string&)> progress;
  // Mesh only this window, x0, x1, y0, y1, z0, z1 in mm (inside the box): the grains that reach
  // into it are meshed whole, then the mesh is cut exactly by the window's six planes. The cut
  // faces of grains are boundary faces of their own marker (pack.face: -2; the window's pore
  // faces -1), and regions keep the grains' ids in the pack.
  std::optional<std::array<double, 6>> window;
  // TetGen is stopped after this many seconds (its refinement can run on for hours around a tiny
  // feature); the attempt then fails like any other (the next default radius is tried). <= 0: no
  // limit.
  double tetgen_time_limit_s = 600.0;
};

// Shape quality of the tetrahedra (kern::tet_quality): the radius ratio R / (3 r), 1 for the
// regular tetrahedron, and the dihedral angles. Histograms count tetrahedra with a value in
// [edges[k], edges[k + 1]), the last bin open above.
struct MeshQuality {
  std::vector<double> radius_ratio_edges;
  std::vector<std::size_t> radius_ratio_counts;
  std::vector<double> min_dihedral_edges;  // of each tetrahedron's smallest dihedral angle, degrees
  std::vector<std::size_t> min_dihedral_counts;
  double radius_ratio_median = 0.0, radius_ratio_max = 0.0;
  double min_dihedral_deg = 0.0, max_dihedral_deg = 0.0;  // over all tetrahedra
  std::size_t above_ratio_1000 = 0;         // slivers by the usual threshold
  std::size_t below_dihedral_5deg = 0;
};

struct MeshResult {
  double merge_radius_mm = 0.0;  // as used
  std::size_t merged_nodes = 0;  // nodes moved by merging
  std::size_t nodes = 0, tetrahedra = 0;
  std::vector<double> region_volume_mm3;  // per grain id (region id = grain id + 1); pore = region 0
  double pore_volume_mm3 = 0.0;
  double min_tet_volume_mm3 = 0.0;
  std::string switches;  // the TetGen switches used
  // The attempts before the one that gave this mesh: "radius R mm, -SWITCHES: why" (TetGen's last
  // lines included; what TetGen prints never reaches the terminal).
  std::vector<std::string> failed_attempts;
  // True when TetGen could not recover the cleaned surfaces exactly (-Y) at any radius tried and
  // the mesh was made without -Y (and without -q): TetGen then adds Steiner points on the
  // surfaces, which stay geometrically the same (the volume checks hold), but grain faces are
  // split and interior quality is not bounded. steiner_points counts the nodes TetGen added.
  bool boundary_steiner = false;
  std::size_t steiner_points = 0;
  // Largest |region volume / cleaned grain volume - 1| (rounding with -Y; with Steiner points on
  // the surfaces up to TetGen's tolerance layer).
  double max_region_volume_error_rel = 0.0;
  MeshQuality quality;
  // With a window: the grains meshed (those reaching into it), the cut faces on its planes and
  // their area (grain side), and the window's volume that the tetrahedra fill.
  std::size_t window_grains = 0;
  std::size_t window_cut_faces = 0;
  double window_cut_area_mm2 = 0.0;
  double window_volume_mm3 = 0.0;
  double window_snap_mm = 0.0;  // points this near a window plane were moved onto it before the cut
};

// Meshes the grains as regions (attribute grain id + 1) inside a bounding box around the pack
// (region 0: pore space). Writes <dir>/pack.node, <dir>/pack.ele (TetGen), <dir>/pack.vtu (cell
// data region: 0 pore, grain id + 1; grain: -1 pore, else the grain id; radius_ratio and
// min_dihedral_deg per tetrahedron), <dir>/mesh.json (the figures of MeshResult) and
// <dir>/pack.poly (the PLC TetGen meshed, for other switches). With a window, also <dir>/pack.face
// (TetGen's format: the window's boundary faces, marker -1 pore and -2 grain cut, and the faces
// between regions, marker grain id + 1 of the grain with the lower id).
// Throws InputError for bad options, std::runtime_error when TetGen fails.
MeshResult mesh_pack(const Pack& pack, const MeshOptions& options, const std::filesystem::path& dir);

// The piecewise linear complex mesh_pack hands TetGen (cleaned contacts, the box as 6 facets with
// marker -1, grain facets marked grain id + 1, a region point per grain and one in the pore),
// written as a TetGen .poly once TetGen has meshed it and the checks hold, so that a user's own
// `tetgen -p...` takes it as it stands. Costs what mesh_pack costs; writes only poly_file.
MeshResult write_tetgen_plc(const Pack& pack, const MeshOptions& options, const std::filesystem::path& poly_file);

}  // namespace s3d

// The mesh pipeline (docs/architecture.md, "The mesh pipeline"): for a merge radius, the cleaned
// surfaces (contact_cleanup.h) -> the PLC (mesh_plc.h) -> TetGen (tetgen_run.h) -> the region
// check (region_check.h) -> the window cut (window_mesh.h) -> the files (mesh_files.h); and the
// attempts over radii and switches until one gives a valid mesh.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "atomic_file.h"
#include "contact_cleanup.h"
#include "mesh_files.h"
#include "mesh_plc.h"
#include "mesh_quality.h"
#include "region_check.h"
#include "settle3d/errors.h"
#include "settle3d/mesh.h"
#include "tetgen_run.h"
#include "text_format.h"
#include "window_mesh.h"

namespace s3d {
namespace {

// The default merge radius is 2 % of the smallest grain's sieve diameter (MeshOptions); more than
// 10 % of it would reshape the small grains, not clean up contacts.
constexpr double kDefaultRadiusFraction = 0.02;
constexpr double kMaxRadiusFraction = 0.10;
// The default radius and, when the clean-up with it fails, the others tried (x the default).
constexpr double kDefaultRadiusFactors[] = {1.0, 0.75, 1.5, 0.5};

// Where an attempt writes: the mesh files into `dir`, or, for `export --format poly`, only the
// PLC TetGen meshed, to `poly_only`.
struct MeshOutput {
  std::filesystem::path dir, poly_only;
  std::vector<std::string> earlier_failures;  // the attempts before this one, for mesh.json
};

// TetGen on the PLC; a failure's message says what the clean-up could not mend and where the PLC
// TetGen was given is kept (`tetgen -d` lists the facets that intersect) without meshing the
// whole pack again. Best effort: a PLC that cannot be written leaves TetGen's message as it is.
TetMesh tetrahedralize_or_explain(const MeshPlc& plc, const std::string& poly, const CleanSurfaces& clean,
                                  double radius, const std::string& switches, const MeshOptions& options,
                                  const MeshOutput& output) {
  try {
    return tetrahedralize_isolated(switches, plc.complex, options.tetgen_time_limit_s);
  } catch (const std::runtime_error& e) {
    std::string what = e.what();
    if (clean.unresolved_contacts > 0)
      what += " (" + std::to_string(clean.unresolved_contacts) +
              " pairs of touching grains could not be cleaned up; a larger merge radius may help)";
    if (!output.dir.empty()) {
      char name[64];
      std::snprintf(name, sizeof name, "failed_plc_%.4g.poly", radius);
      try {
        std::filesystem::create_directories(output.dir);
        write_file_atomically(output.dir / name, poly);
        what += "; the PLC it was given: " + (output.dir / name).string() + " (tetgen -d lists intersecting facets)";
      } catch (const std::exception&) {
      }
    }
    if (dynamic_cast<const TetgenTimeout*>(&e)) throw TetgenTimeout(what);
    throw std::runtime_error(what);
  }
}

// One attempt: clean up with this radius, tetrahedralise, check, cut, write. Throws
// std::runtime_error when TetGen fails or its regions do not match the grains.
MeshResult mesh_with_radius(const Pack& pack, double radius, const std::string& switches, const MeshOutput& output,
                            const MeshOptions& options, const WindowCut* window) {
  auto stage = [&](const std::string& what) {
    if (options.progress) options.progress(what);
  };
  stage("cleaning up the contacts of " + std::to_string(pack.grains.size()) + " grains (merge radius " +
        three_digits(radius) + " mm)");
  const CleanSurfaces clean = clean_contacts(pack, radius);
  if (clean.faces.empty()) throw std::runtime_error("mesh: the contact clean-up left no surfaces");
  const MeshPlc plc = make_mesh_plc(pack, clean, window ? &window->box : nullptr);
  const std::string poly = mesh_plc_text(plc, radius, switches);

  stage("TetGen -" + switches + ": " + std::to_string(clean.faces.size()) + " faces, " +
        std::to_string(clean.nodes.size()) + " nodes");
  TetMesh tets = tetrahedralize_or_explain(plc, poly, clean, radius, switches, options, output);

  stage("checking " + std::to_string(tets.region.size()) + " tetrahedra and writing the files");
  MeshResult result;
  result.merge_radius_mm = radius;
  result.merged_nodes = clean.moved_nodes;
  result.switches = switches;
  result.failed_attempts = output.earlier_failures;
  result.boundary_steiner = switches.find('Y') == std::string::npos;
  RegionMesh mesh = read_regions(std::move(tets), plc, result);
  check_regions(pack, clean, plc, result.boundary_steiner, result);
  const std::size_t plc_nodes = plc.complex.node_count();
  result.steiner_points = result.nodes > plc_nodes ? result.nodes - plc_nodes : 0;

  std::string face_text;
  if (window) {
    stage("cutting the mesh to the window");
    mesh = cut_to_window(mesh, *window, radius, result);
    face_text = window_face_text(mesh.soup, result);
  }
  const TetShapes shapes = measure_tet_shapes(mesh.soup.points, mesh.soup.tets);
  result.quality = shapes.summary;
  if (!output.poly_only.empty()) {
    write_file_atomically(output.poly_only, poly);
    return result;
  }
  write_mesh_files(output.dir, mesh.soup, shapes, result, poly, face_text);
  return result;
}

MeshResult mesh_or_plc(const Pack& whole, const MeshOptions& options, const MeshOutput& output) {
  if (whole.grains.empty()) throw InputError("mesh: the pack has no grains");
  WindowCut cut;
  Pack windowed;
  if (options.window) {
    const auto& w = *options.window;
    for (int a = 0; a < 3; ++a) {
      const double lo = whole.scene.box_origin[a], hi = lo + whole.scene.box_size[a];
      if (!(w[2 * a] < w[2 * a + 1]) || w[2 * a] < lo || w[2 * a + 1] > hi)
        throw InputError(std::string("mesh: --window: the ") + "xyz"[a] + " range " + three_digits(w[2 * a]) + ".." +
                         three_digits(w[2 * a + 1]) + " mm is not an increasing range inside the box (" + three_digits(lo) +
                         ".." + three_digits(hi) + " mm)");
    }
    if (!output.poly_only.empty()) throw InputError("mesh: a window is for `mesh`, not for `export --format poly`");
    windowed = window_subpack(whole, w, cut);
    if (windowed.grains.empty()) throw InputError("mesh: --window: no grain reaches into the window");
  }
  const Pack& pack = options.window ? windowed : whole;
  const WindowCut* window = options.window ? &cut : nullptr;
  const double sieve = pack.smallest_sieve();
  const double radius = options.merge_radius_mm;
  if (!std::isfinite(radius))
    throw InputError("mesh: merge radius must be a finite number of mm (<= 0: default), got " +
                     std::to_string(radius));
  if (radius > kMaxRadiusFraction * sieve)
    throw InputError("mesh: merge radius " + std::to_string(radius) + " mm is more than 10 % of the "
                     "smallest grain's sieve diameter (" + std::to_string(sieve) + " mm)");
  const std::string switches = tetgen_switches(options.tetgen_switches);
  const std::string fallback = tetgen_switches(options.tetgen_switches, false);
  // Default radius: the clean-up occasionally leaves a contact TetGen cannot recover or an overlap
  // (docs/analysis.md); another radius moves the nodes differently and usually avoids it. So the
  // default tries a few radii around 2 % and reports the one that worked. A radius given is the
  // only one tried.
  std::vector<double> radii;
  if (radius > 0.0) {
    radii.push_back(radius);
  } else {
    for (const double factor : kDefaultRadiusFactors) radii.push_back(factor * kDefaultRadiusFraction * sieve);
  }
  MeshOutput this_output = output;
  // Each attempt's stages are said with its number among those that may come (the radii with
  // exact surfaces, then the radii with Steiner points on them).
  const std::size_t attempts = (options.surfaces != MeshOptions::Surfaces::steiner ? radii.size() : 0) +
                               (options.surfaces != MeshOptions::Surfaces::exact ? radii.size() : 0);
  std::size_t attempt_number = 0;
  bool timed_out = false;
  auto attempt = [&](double r, const std::string& with) -> std::optional<MeshResult> {
    ++attempt_number;
    MeshOptions numbered = options;
    if (options.progress) {
      const std::string prefix = "attempt " + std::to_string(attempt_number) + " of at most " + std::to_string(attempts) +
                                 " (merge radius " + three_digits(r) + " mm, -" + with + "): ";
      numbered.progress = [&options, prefix](const std::string& what) { options.progress(prefix + what); };
    }
    try {
      return mesh_with_radius(pack, r, with, this_output, numbered, window);
    } catch (const std::runtime_error& e) {
      timed_out = timed_out || dynamic_cast<const TetgenTimeout*>(&e) != nullptr;
      this_output.earlier_failures.push_back("radius " + three_digits(r) + " mm, -" + with + ": " + e.what());
      if (options.progress) options.progress("merge radius " + three_digits(r) + " mm, -" + with + " failed (" + e.what() + ")");
      return std::nullopt;
    }
  };
  using Surfaces = MeshOptions::Surfaces;
  // Fail fast: once TetGen's quality refinement has run out of time, the other radii would
  // only spend the time limit again on the same features.
  if (options.surfaces != Surfaces::steiner)
    for (std::size_t k = 0; k < radii.size(); ++k) {
      if (std::optional<MeshResult> m = attempt(radii[k], switches)) return *m;
      if (timed_out && k + 1 < radii.size()) {
        attempt_number += radii.size() - k - 1;
        if (options.progress)
          options.progress("TetGen's quality refinement ran out of time: the other merge radii are skipped");
        break;
      }
    }
  // Exact surfaces failed (or were not asked for): TetGen may put Steiner points on them (said
  // in the result and mesh.json). Without quality refinement that is quick, so every radius is
  // tried: another radius cleans the contacts up differently.
  if (options.surfaces != Surfaces::exact) {
    if (options.progress && options.surfaces == Surfaces::automatic)
      options.progress("retrying without -Y: TetGen may add Steiner points on the surfaces");
    for (const double r : radii)
      if (std::optional<MeshResult> m = attempt(r, fallback)) return *m;
  }
  std::string failures;
  for (const std::string& f : this_output.earlier_failures) failures += "\n  " + f;
  throw std::runtime_error(std::string("mesh: no ") + (radius > 0.0 ? "" : "default ") +
                           "merge radius gave a valid mesh, with or without -Y:" + failures +
                           "\nWhat may help: mesh a part of the pack with --window x0,x1,y0,y1,z0,z1; "
                           "--surfaces steiner (no quality refinement, the quickest); another --merge-radius; "
                           "a longer --tetgen-time-limit when TetGen ran out of time");
}

}  // namespace

MeshResult mesh_pack(const Pack& pack, const MeshOptions& options, const std::filesystem::path& dir) {
  return mesh_or_plc(pack, options, {dir, {}, {}});
}

MeshResult write_tetgen_plc(const Pack& pack, const MeshOptions& options, const std::filesystem::path& poly_file) {
  if (poly_file.empty()) throw InputError("mesh: no .poly file name given");
  return mesh_or_plc(pack, options, {{}, poly_file, {}});
}

}  // namespace s3d

// settle3d mesh: clean up the contacts of a saved pack and tetrahedralise it with TetGen.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "cli_checks.h"
#include "cli_parse.h"
#include "command.h"
#include "mesh_failure.h"
#include "settle3d/errors.h"
#include "settle3d/mesh.h"
#include "settle3d/output_folder.h"
#include "settle3d/pack_file.h"

namespace s3d::cli {
namespace {

namespace fs = std::filesystem;

struct MeshArgs {
  std::string pack, out, tetgen_switches, window, surfaces = "auto";
  std::optional<double> merge_radius;
  double time_limit_s = 600.0;
  bool progress = false;
};

int cmd_mesh(const MeshArgs& args) {
  const std::optional<double>& merge_radius = args.merge_radius;
  if (merge_radius && !(*merge_radius > 0.0))
    throw s3d::InputError("mesh: --merge-radius must be > 0 mm (leave it out for the default)");
  const s3d::Pack pack = s3d::read_pack_file(args.pack);
  const fs::path dir(args.out);
  s3d::OutputFolder folder(dir, "mesh");
  s3d::MeshOptions o;
  o.merge_radius_mm = merge_radius.value_or(0.0);
  o.tetgen_switches = args.tetgen_switches;
  if (!args.window.empty()) o.window = parse_six(args.window, "--window");
  o.tetgen_time_limit_s = args.time_limit_s;
  using Surfaces = s3d::MeshOptions::Surfaces;
  o.surfaces = args.surfaces == "exact" ? Surfaces::exact : args.surfaces == "steiner" ? Surfaces::steiner : Surfaces::automatic;
  if (args.progress || ::isatty(STDERR_FILENO))
    o.progress = [](const std::string& stage) { std::fprintf(stderr, "mesh: %s\n", stage.c_str()); };
  const std::optional<s3d::MeshResult> meshed = mesh_or_say_why([&] { return s3d::mesh_pack(pack, o, dir); });
  if (!meshed) return 1;
  const s3d::MeshResult& r = *meshed;
  folder.finish();  // an earlier mesh's pack.face (a window) or failed PLCs go
  std::printf("%zu nodes, %zu tetrahedra; merge radius %g mm (%zu nodes merged); smallest tetrahedron %.3g mm3\n",
              r.nodes, r.tetrahedra, r.merge_radius_mm, r.merged_nodes, r.min_tet_volume_mm3);
  const s3d::MeshQuality& q = r.quality;
  std::printf("quality: radius ratio R/3r median %.3g, max %.3g, %zu above 1000; dihedral angles %.3g to %.4g deg, "
              "%zu tetrahedra with one below 5 deg (TetGen -%s; histograms in mesh.json)\n",
              q.radius_ratio_median, q.radius_ratio_max, q.above_ratio_1000, q.min_dihedral_deg, q.max_dihedral_deg,
              q.below_dihedral_5deg, r.switches.c_str());
  if (!r.failed_attempts.empty())
    std::printf("%zu attempt(s) failed before this one (mesh.json, failed_attempts), the first: %s\n",
                r.failed_attempts.size(), r.failed_attempts.front().c_str());
  if (r.boundary_steiner)
    std::printf("note: meshed without -Y and -q (%s): %zu Steiner points on the surfaces (grain faces split, same "
                "geometry; region volumes within %.2g of the grains'), no quality bound (docs/analysis.md)\n",
                o.surfaces == Surfaces::steiner ? "--surfaces steiner"
                                                : "TetGen could not keep the surfaces exact at any merge radius tried",
                r.steiner_points, r.max_region_volume_error_rel);
  if (o.window)
    std::printf("window: %zu grains meshed, %zu cut faces (%.4g mm2 of grain cut by the window's planes); "
                "pack.face has the boundary markers\n",
                r.window_grains, r.window_cut_faces, r.window_cut_area_mm2);
  std::cout << "mesh: " << (dir / "pack.node").string() << ", pack.ele, pack.vtu, mesh.json\n";
  return 0;
}

}  // namespace

Command add_mesh_command(CLI::App& app) {
  auto args = std::make_shared<MeshArgs>();
  CLI::App* mesh = app.add_subcommand("mesh", "tetrahedral mesh of a saved pack (TetGen), grains as regions");
  mesh->add_option("pack", args->pack, "pack file (pack.s3d)")->required();
  mesh->add_option("-o,--out", args->out, "output folder")->required();
  mesh->add_option("--merge-radius", args->merge_radius,
                   "merge nodes of different grains closer than this, mm (default: 2 % of the smallest grain)");
  mesh->add_option("--window", args->window,
                   "mesh only x0,x1,y0,y1,z0,z1 (mm): grains cut exactly by its planes, cut faces marked -2");
  mesh->add_option("--tetgen-time-limit", args->time_limit_s,
                   "stop TetGen after this many seconds (a merge radius that takes longer counts as failed; 0: none)")
      ->capture_default_str()
      ->check(s3d::cli::non_negative());
  mesh->add_option("--surfaces", args->surfaces,
                   "auto: keep the cleaned surfaces exact (-Y, quality -q1.414), and if TetGen cannot at any radius, let it "
                   "split them with Steiner points (no -Y, no -q); exact or steiner: only that")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "exact", "steiner"}));
  mesh->add_option("--tetgen", args->tetgen_switches,
                   "TetGen switches added to the defaults pq1.414YAQ, e.g. a0.0001 (volume bound)");
  mesh->add_flag("--progress", args->progress, "a line per attempt and stage on stderr, also when it is not a terminal");

  return {mesh, [args] { return cmd_mesh(*args); }};
}

}  // namespace s3d::cli

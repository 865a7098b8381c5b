// settle3d export: a saved pack in another format (geometry, voxel image, grain table).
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
#include "settle3d/analysis.h"
#include "settle3d/contacts.h"
#include "settle3d/errors.h"
#include "settle3d/exports.h"
#include "settle3d/grain_shape.h"
#include "settle3d/mesh.h"
#include "settle3d/pack_file.h"

namespace s3d::cli {
namespace {

namespace fs = std::filesystem;

struct ExportArgs {
  std::string pack, format, out;
  double voxel = 0.0;
  std::optional<int> pore_value;  // unset: the preset's, else 0
  std::string units, consumer, labels, window;
  bool raw_poly = false;
};

int export_command(const ExportArgs& args) {
  const s3d::Pack pack = s3d::read_pack_file(args.pack);
  const fs::path out(args.out);
  if (!out.parent_path().empty()) prepare_output_dir(out.parent_path());
  const std::string& f = args.format;
  if (f != "poly" && args.raw_poly) throw s3d::InputError("export: --raw applies to --format poly only");
  if (f != "raw" && (args.voxel != 0.0 || !args.labels.empty() || args.pore_value || !args.units.empty() ||
                     !args.consumer.empty() || !args.window.empty()))
    throw s3d::InputError("export: --voxel, --pore-value, --units, --for, --labels and --window apply to --format raw only");
  if (f == "obj") s3d::write_obj(pack, out);
  else if (f == "wrl") s3d::write_vrml(pack, out);
  else if (f == "poly" && args.raw_poly) {
    s3d::write_poly(pack, out);
    std::fprintf(stderr, "settle3d: warning: %s is the raw PLC: touching grains' facets intersect, so TetGen "
                 "rejects it; without --raw the contacts are cleaned up and the box added\n", out.string().c_str());
  } else if (f == "poly") {
    s3d::MeshOptions o;
    if (::isatty(STDERR_FILENO)) o.progress = [](const std::string& stage) { std::fprintf(stderr, "poly: %s\n", stage.c_str()); };
    const std::optional<s3d::MeshResult> meshed = mesh_or_say_why([&] { return s3d::write_tetgen_plc(pack, o, out); });
    if (!meshed) return 1;
    const s3d::MeshResult& r = *meshed;
    std::printf("%s: TetGen PLC, contacts cleaned up (merge radius %g mm, %zu nodes merged), box and regions; "
                "TetGen -%s meshed it into %zu tetrahedra\n",
                out.string().c_str(), r.merge_radius_mm, r.merged_nodes, r.switches.c_str(), r.tetrahedra);
  }
  else if (f == "stl") s3d::write_stl(pack, out);
  else if (f == "stla") s3d::write_stl_ascii(pack, out);
  else if (f == "vtp") s3d::write_vtp(pack, out);
  else if (f == "ply") s3d::write_ply(pack, out);
  else if (f == "csv") {
    const s3d::PackAnalysis analysis = s3d::analyze(pack);
    s3d::write_grain_csv(pack, s3d::find_contacts(pack), analysis,
                         s3d::analyze_shapes(pack, analysis.grain_volume_in_box), out);
  }
  else if (f == "raw") {
    s3d::VoxelOptions o;
    if (!(args.voxel > 0.0)) throw s3d::InputError("export --format raw needs --voxel SIZE_MM > 0");
    o.voxel_mm = args.voxel;
    // The preset first; options given explicitly override it.
    if (args.consumer == "pnextract") s3d::apply_voxel_preset(o, s3d::VoxelConsumer::pnextract);
    else if (args.consumer == "porespy") s3d::apply_voxel_preset(o, s3d::VoxelConsumer::porespy);
    if (args.pore_value) o.pore_value = *args.pore_value;
    if (args.units == "mm") o.header_unit = s3d::VoxelOptions::HeaderUnit::mm;
    else if (args.units == "um") o.header_unit = s3d::VoxelOptions::HeaderUnit::um;
    else if (args.units == "m") o.header_unit = s3d::VoxelOptions::HeaderUnit::m;
    if (!args.window.empty()) o.window = parse_six(args.window, "--window");
    if (args.labels == "grain") o.labels = s3d::VoxelOptions::Labels::grain;
    else if (args.labels == "type") o.labels = s3d::VoxelOptions::Labels::type;
    s3d::check_voxel_for_pack(pack, o.voxel_mm, "--voxel");
    fs::path base = out;
    if (base.extension() == ".raw" || base.extension() == ".mhd") base.replace_extension();
    std::error_code ec;
    if (!base.has_filename() || base.filename() == "." || fs::is_directory(base, ec))
      throw s3d::InputError("export --format raw -o " + out.string() + ": is a folder; give a base name (e.g. " +
                            (base.has_filename() ? base : base.parent_path()).string() +
                            "/image writes image.raw and image.mhd there)");
    const s3d::VoxelResult r = s3d::write_voxels(pack, o, base);
    std::printf("%llu x %llu x %llu voxels of %g mm, porosity %.2f %%, pore %d, header in %s: %s.mhd\n",
                (unsigned long long)r.dims[0], (unsigned long long)r.dims[1], (unsigned long long)r.dims[2],
                o.voxel_mm, 100.0 * r.porosity, o.pore_value, s3d::header_unit_name(o.header_unit),
                base.string().c_str());
  } else {
    throw s3d::InputError("export: unknown format \"" + f + "\" (obj, wrl, poly, stl, stla, vtp, ply, raw, csv)");
  }
  return 0;
}

}  // namespace

Command add_export_command(CLI::App& app) {
  auto args = std::make_shared<ExportArgs>();
  CLI::App* exp = app.add_subcommand("export", "write a saved pack in another format");
  exp->add_option("pack", args->pack, "pack file (pack.s3d)")->required();
  exp->add_option("--format", args->format,
                  "obj, wrl, poly (TetGen PLC, meshed by TetGen first to make sure), stl (binary), stla (ASCII), vtp, "
                  "ply (binary, float32 points), raw (voxels), csv")
      ->required();
  exp->add_option("-o,--out", args->out, "output file (raw: base name, .raw and .mhd are written)")->required();
  exp->add_option("--voxel", args->voxel, "voxel size in mm (raw)");
  exp->add_flag("--raw", args->raw_poly,
                "poly: the grains' surfaces as they are, without the contact clean-up and the box (TetGen rejects it "
                "where grains touch)");
  exp->add_option("--pore-value", args->pore_value,
                  "value of pore voxels (grains get the other): 0 (default; pnextract) or 1 (PoreSpy)")
      ->check(CLI::IsMember({0, 1}));
  exp->add_option("--units", args->units,
                  "unit of ElementSpacing and Offset in the .mhd: mm (default), um or m; the header's Unit key "
                  "(metres per unit) tells pnextract")
      ->check(CLI::IsMember({"mm", "um", "m"}));
  exp->add_option("--for", args->consumer,
                  "preset for a consumer: pnextract (pore 0, um) or porespy (pore 1, m); --pore-value and "
                  "--units override it")
      ->check(CLI::IsMember({"pnextract", "porespy"}));
  exp->add_option("--labels", args->labels,
                  "also BASE_labels.raw/.mhd: grain (uint32, grain id + 1) or type (uint8, kind index + 1); 0 is pore")
      ->check(CLI::IsMember({"grain", "type"}));
  exp->add_option("--window", args->window,
                  "raw: only x0,x1,y0,y1,z0,z1 (mm, as mesh --window): whole voxels from x0, y0, z0; only the grains "
                  "reaching into it are voxelised");

  return {exp, [args] { return export_command(*args); }};
}

}  // namespace s3d::cli

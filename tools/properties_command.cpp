// settle3d properties: permeability, formation factor, thermal conductivity and elastic moduli of a pack or image.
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
#include "interrupts.h"
#include "settle3d/errors.h"
#include "settle3d/output_folder.h"
#include "settle3d/properties.h"
#include "settle3d/simulation.h"

namespace s3d::cli {
namespace {

namespace fs = std::filesystem;

struct PropertiesArgs {
  std::string input, out;
  std::string compute = "permeability,formation_factor,thermal";
  std::string axes = "x,y,z";
  std::optional<double> voxel;
  std::string window, pore_labels, labels, conductivity, moduli, density;
  std::string boundary = "walls";
  std::string pore_fluid = "water";
  double tolerance = 1e-4;
  int max_iterations = 500;
  double clay_conductivity = 0.0;
  double max_memory_gb = 16.0;
  int threads = 0;
  bool fields = false, quiet = false, saturated = false, force = false;
};

int properties_command(const PropertiesArgs& args) {
  s3d::PropertiesOptions o;
  o.compute.clear();
  for (const std::string& c : split_list(args.compute)) {
    if (c == "permeability") o.compute.push_back(s3d::Property::permeability);
    else if (c == "formation_factor") o.compute.push_back(s3d::Property::formation_factor);
    else if (c == "thermal") o.compute.push_back(s3d::Property::thermal);
    else if (c == "elastic") o.compute.push_back(s3d::Property::elastic);
    else throw s3d::InputError("--compute: unknown property \"" + c + "\" (permeability, formation_factor, thermal, elastic)");
  }
  o.axes.clear();
  for (const std::string& a : split_list(args.axes)) {
    if (a != "x" && a != "y" && a != "z") throw s3d::InputError("--axes: \"" + a + "\" is not x, y or z");
    o.axes.push_back(a[0] - 'x');
  }
  if (args.boundary == "periodic") o.boundary = s3d::PropertyBoundary::periodic;
  else if (args.boundary == "walls") o.boundary = s3d::PropertyBoundary::walls;
  else o.boundary = s3d::PropertyBoundary::symmetry;
  for (const std::string& l : split_list(args.pore_labels)) o.pore_labels.push_back(label_value(l, "--pore-labels"));
  std::map<std::uint16_t, std::string> names;
  for (const auto& [label, name] : split_pairs(args.labels, "--labels")) names[label_value(label, "--labels")] = name;
  for (const auto& [name, value] : split_pairs(args.conductivity, "--conductivity")) {
    const std::optional<double> v = whole_number(value);
    if (!v || !(*v > 0.0)) throw s3d::InputError("--conductivity " + name + ": \"" + value + "\" is not a positive number (W/m/K)");
    o.thermal_conductivity[name] = *v;
  }
  for (const auto& [name, km] : parse_moduli(args.moduli)) o.elastic_moduli[name] = km;
  for (const auto& [name, value] : split_pairs(args.density, "--density")) {
    const std::optional<double> v = whole_number(value);
    if (!v || !(*v > 0.0)) throw s3d::InputError("--density " + name + ": \"" + value + "\" is not a positive density (g/cm3)");
    o.density[name] = *v;
  }
  o.saturated = args.saturated;
  o.force = args.force;
  o.pore_fluid = args.pore_fluid;
  o.tolerance = args.tolerance;
  o.max_iterations = args.max_iterations;
  o.clay_conductivity = args.clay_conductivity;
  o.max_memory_gb = args.max_memory_gb;
  o.keep_fields = args.fields;

  // The image: a pack voxelised here, or a MetaImage; the window in mm (pack) or voxels (image).
  const fs::path input(args.input);
  s3d::LabelledImage image = s3d::load_labelled_image(input, args.voxel, names);
  if (!args.window.empty()) image = s3d::crop_window(image, parse_six(args.window, "--window"));
  if (!args.quiet)
    for (const std::string& w : image.warnings) std::fprintf(stderr, "settle3d: warning: %s: %s\n", input.c_str(), w.c_str());

  s3d::OutputFolder folder(args.out, "properties");
  const bool progress = !args.quiet && ::isatty(STDERR_FILENO);
  if (progress)
    o.progress = [](const std::string& solve, int it, double res, double eta) {
      if (eta >= 0.0)
        std::fprintf(stderr, "\r  %s: iteration %d, residual %.2e, about %.0f s left      ", solve.c_str(), it, res, eta);
      else
        std::fprintf(stderr, "\r  %s: iteration %d, residual %.2e                    ", solve.c_str(), it, res);
      std::fflush(stderr);
    };
  std::optional<InterruptScope> interrupts(std::in_place);
  o.cancel = &Interrupts::stop;
  const s3d::ThreadLimit thread_limit(args.threads);
  s3d::PropertiesResult r;
  try {
    r = s3d::compute_properties(image, o);
  } catch (const s3d::Cancelled&) {
    if (progress) std::fprintf(stderr, "\n");
    std::fprintf(stderr, "settle3d: interrupted; nothing written\n");
    return 130;
  }
  interrupts.reset();
  if (progress) std::fprintf(stderr, "\n");
  s3d::write_properties(r, folder.dir());
  folder.finish();
  if (!args.quiet) {
    for (std::size_t i = image.warnings.size(); i < r.warnings.size(); ++i)
      std::fprintf(stderr, "settle3d: warning: %s\n", r.warnings[i].c_str());
    std::cout << s3d::properties_summary(r);
    std::cout << "written to " << (folder.dir() / "properties.json").string()
              << (args.fields ? " (and the fields_*.vti, velocity_<axis>.png)" : "") << "\n";
  }
  return 0;
}

}  // namespace

Command add_properties_command(CLI::App& app) {
  auto args = std::make_shared<PropertiesArgs>();
  CLI::App* props = app.add_subcommand(
      "properties", "permeability, formation factor and thermal conductivity of a pack or a labelled image "
                    "(docs/petrophysics.md)");
  props->add_option("input", args->input, "pack file (.s3d), diagenesis image or any MetaImage (.mhd) of uint8/uint16 labels")
      ->required();
  props->add_option("-o,--out", args->out, "output folder (properties.json, fields)")->required();
  props->add_option("--compute", args->compute,
                    "permeability, formation_factor, thermal, elastic (comma-separated; elastic is not in the default)")
      ->capture_default_str();
  props->add_option("--axes", args->axes, "axes to drive the flow and the gradients along")->capture_default_str();
  props->add_option("--voxel", args->voxel,
                    "voxel size, mm: a pack is voxelised at it (default: 1/20 of its smallest grain, as diagenesis); "
                    "an image's overrides its header")
      ->check(s3d::cli::positive());
  props->add_option("--window", args->window,
                    "x0,x1,y0,y1,z0,z1: mm from the box's origin for a pack, voxel indices for an image");
  props->add_option("--pore-labels", args->pore_labels, "labels that are pore space (default: those named pore; an "
                                                       "image without a label table: 0)");
  props->add_option("--labels", args->labels, "names of an image's labels, e.g. 0=pore,1=quartz,2=clay (thermal needs them)");
  props->add_option("--boundary", args->boundary,
                    "walls: a pressure drop (potential difference) between the two faces normal to the axis, no-slip "
                    "(insulating) sides; symmetry: mirror sides; periodic: the image repeats along every axis")
      ->capture_default_str()
      ->check(CLI::IsMember({"walls", "symmetry", "periodic"}));
  props->add_option("--tolerance", args->tolerance, "relative residual of each solve")->capture_default_str();
  props->add_option("--max-iterations", args->max_iterations, "per solve")->capture_default_str()->check(CLI::Range(1, 100000));
  props->add_option("--pore-fluid", args->pore_fluid, "thermal: the fluid in the pores, water or air (or a name given a "
                                                     "--conductivity)")
      ->capture_default_str();
  props->add_option("--conductivity", args->conductivity,
                    "thermal conductivities, W/m/K, e.g. quartz=7.7,clay=1.8 (defaults: quartz 7.7, feldspar 2.3, mica 2.0, "
                    "clay 1.8, water 0.6, air 0.026)");
  props->add_option("--clay-conductivity", args->clay_conductivity,
                    "formation factor: the clay's conductivity relative to the brine's (default 0: insulating)")
      ->capture_default_str();
  props->add_option("--moduli", args->moduli,
                    "elastic: BULK:SHEAR moduli in GPa per phase, e.g. clay=21:7 (defaults: quartz and quartz_cement 37:44, "
                    "feldspar 37.5:15, mica 52:30.9, clay 21:7, water 2.25:0)");
  props->add_option("--density", args->density, "elastic: densities in g/cm3 per phase for the wave speeds, e.g. clay=2.58");
  props->add_flag("--saturated", args->saturated,
                  "elastic: the pores hold the pore fluid (undrained) instead of being empty (dry)");
  props->add_flag("--force", args->force, "elastic: also for a settled pack without cement (its moduli measure the voxel)");
  props->add_option("--max-memory", args->max_memory_gb, "refuse an image whose estimate exceeds this, GB")
      ->capture_default_str()
      ->check(s3d::cli::positive());
  props->add_option("--threads", args->threads, "worker threads (default: all cores)")->check(CLI::Range(1, 1024));
  props->add_flag("--fields", args->fields, "also fields_<axis>.vti (velocity, pressure, potential) and velocity_<axis>.png");
  props->add_flag("--quiet", args->quiet, "no progress line and no summary");

  return {props, [args] { return properties_command(*args); }};
}

}  // namespace s3d::cli

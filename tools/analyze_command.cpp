// settle3d analyze: porosities, thin sections, profiles, contacts and shapes of a saved pack.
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
#include "settle3d/analysis.h"
#include "settle3d/contacts.h"
#include "settle3d/errors.h"
#include "settle3d/exports.h"
#include "settle3d/grain_shape.h"
#include "settle3d/output_folder.h"
#include "settle3d/pack_file.h"
#include "settle3d/sections.h"

namespace s3d::cli {
namespace {

namespace fs = std::filesystem;

// "x=50%,y=1.2,z=30%": planes normal to an axis at a percentage of the box or at a distance in mm
// from the box's origin corner.
std::vector<s3d::SectionPlane> parse_sections(const std::string& text, const s3d::Scene& scene) {
  std::vector<s3d::SectionPlane> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    const auto eq = item.find('=');
    if (eq != 1 || (item[0] != 'x' && item[0] != 'y' && item[0] != 'z'))
      throw s3d::InputError("--sections: \"" + item + "\" is not AXIS=POSITION (e.g. x=50% or y=1.2)");
    const int axis = item[0] - 'x';
    std::string value = item.substr(2);
    const bool percent = !value.empty() && value.back() == '%';
    if (percent) value.pop_back();
    if (value.size() > 2 && value.substr(value.size() - 2) == "mm") value.resize(value.size() - 2);
    const std::optional<double> number = whole_number(value);
    if (!number) throw s3d::InputError("--sections: \"" + item + "\" has no number after '='");
    const double v = *number;
    const double size = scene.box_size[axis];
    const double at = percent ? v / 100.0 * size : v;
    if (at < 0.0 || at > size)
      throw s3d::InputError("--sections: " + item + " lies outside the box (0 to " + std::to_string(size) + " mm along " +
                            item[0] + ")");
    out.push_back({static_cast<s3d::Axis>(axis), scene.box_origin[axis] + at});
  }
  if (out.empty()) throw s3d::InputError("--sections: give at least one plane, e.g. x=50%");
  return out;
}

struct AnalyzeArgs {
  std::string pack;
  std::string out_dir;
  std::string sections = "x=50%,y=50%,z=50%";
  std::string window = "";
  int slabs = 60;
  bool quiet = false;
};

int analyze_command(const AnalyzeArgs& args) {
  const s3d::Pack pack = s3d::read_pack_file(args.pack);
  const std::vector<s3d::SectionPlane> planes = parse_sections(args.sections, pack.scene);
  // The window: a margin (mm) from walls, floor and top, or six coordinates x0,x1,y0,y1,z0,z1.
  s3d::Region window;
  if (args.window.find(',') != std::string::npos) {
    const std::array<double, 6> v = parse_six(args.window, "--window");
    for (int k = 0; k < 3; ++k) {
      window.lo[k] = v[2 * k];
      window.hi[k] = v[2 * k + 1];
      if (!(window.hi[k] > window.lo[k]) || window.lo[k] < pack.scene.box_origin[k] ||
          window.hi[k] > pack.scene.box_origin[k] + pack.scene.box_size[k])
        throw s3d::InputError(std::string("--window: the ") + "xyz"[k] + " range must be increasing and inside the box");
    }
  } else {
    double margin = 0.0;
    if (!args.window.empty()) {
      const std::optional<double> number = whole_number(args.window);
      if (!number) throw s3d::InputError("--window: \"" + args.window + "\" is not a margin in mm");
      margin = *number;
    } else {
      // Default: two mean grain diameters away from walls, floor and top (where the wall effect
      // has faded), but never more than a third of the box, so small boxes keep a window.
      double d = 0.0;
      for (const auto& g : pack.grains) d += g.sieve_diameter;
      if (!pack.grains.empty()) d /= static_cast<double>(pack.grains.size());
      const auto& size = pack.scene.box_size;
      margin = std::min(2.0 * d, std::min({size[0], size[1], size[2]}) / 3.0);
    }
    window = s3d::interior_window(pack, margin);
  }
  if (args.slabs < 1 || args.slabs > 100000) throw s3d::InputError("--slabs must be from 1 to 100000");
  const fs::path out = args.out_dir.empty() ? fs::path(args.pack).parent_path() / "analysis" : fs::path(args.out_dir);
  s3d::OutputFolder folder(out, "analyze");

  const s3d::PackAnalysis analysis = s3d::analyze(pack);
  s3d::AnalysisExtras x;
  for (const auto& p : planes) {
    x.sections.push_back(s3d::cut_section(pack, p));
    char name[64];
    std::snprintf(name, sizeof name, "section_%s_%.4g.png", s3d::axis_name(p.axis), p.position_mm);
    s3d::write_section_png(pack, x.sections.back(), out / name);
  }
  const s3d::PackContacts contacts = s3d::find_contacts(pack);
  x.contacts = &contacts;
  x.window = window;
  x.window_porosity = s3d::porosity_in(pack, window);
  x.window_contacts_mean = s3d::mean_contacts_in(pack, contacts, window.lo, window.hi);
  for (s3d::Axis a : {s3d::Axis::x, s3d::Axis::y, s3d::Axis::z}) {
    const s3d::PorosityProfile profile = s3d::porosity_profile(pack, a, static_cast<std::size_t>(args.slabs));
    s3d::write_profile_csv(profile, out / (std::string("profile_") + s3d::axis_name(a) + ".csv"));
    s3d::write_profile_png(profile, out / (std::string("profile_") + s3d::axis_name(a) + ".png"));
  }
  const s3d::PackShapes shapes = s3d::analyze_shapes(pack, analysis.grain_volume_in_box);
  x.shapes = &shapes;
  s3d::write_grain_csv(pack, contacts, analysis, shapes, out / "grains.csv");
  s3d::write_analysis_json(pack, analysis, x, out / "analysis.json");
  folder.finish();  // an earlier analysis's sections at other planes go
  if (!args.quiet) {
    std::cout << s3d::summary(pack, analysis);
    double mean2d = 0.0;
    for (const auto& s : x.sections) {
      std::printf("section %s = %.4g mm: 2d porosity %.2f %%\n", s3d::axis_name(s.plane.axis), s.plane.position_mm,
                  100.0 * s.porosity);
      mean2d += s.porosity / x.sections.size();
    }
    std::printf("2d porosity, mean of the sections: %.2f %% (3d: %.2f %%)\n", 100.0 * mean2d,
                100.0 * analysis.porosity_total);
    std::printf("window [%.3g..%.3g] x [%.3g..%.3g] x [%.3g..%.3g] mm: porosity %.2f %%, %.2f contacts per grain\n",
                window.lo[0], window.hi[0], window.lo[1], window.hi[1], window.lo[2], window.hi[2],
                100.0 * x.window_porosity.porosity, x.window_contacts_mean);
    std::printf("contacts per grain: %.2f (all grains)\n", contacts.mean);
    for (const s3d::ShapeGroup& g : shapes.groups)
      std::printf("shape %s (%zu grains): sphericity %.3f, I/L %.3f, S/I %.3f, convexity %.4f; "
                  "fabric: long axes F_yy %.3f, short axes F_yy %.3f (1/3 random, 1 all vertical)\n",
                  g.name.c_str(), g.grains, g.sphericity.mean, g.elongation.mean, g.flatness.mean, g.convexity.mean,
                  g.long_axes.f[1][1], g.short_axes.f[1][1]);
    std::cout << "written to " << out.string() << "\n";
  }
  return 0;
}

}  // namespace

Command add_analyze_command(CLI::App& app) {
  auto args = std::make_shared<AnalyzeArgs>();
  CLI::App* analyze = app.add_subcommand("analyze", "analyse a saved pack: porosities, thin sections, profiles, contacts");
  analyze->add_option("pack", args->pack, "pack file (pack.s3d)")->required();
  analyze->add_option("-o,--out", args->out_dir, "output folder (default: analysis/ beside the pack)");
  analyze->add_option("--sections", args->sections,
                      "cutting planes, AXIS=POSITION[,...]: percent of the box or mm from its origin corner")
      ->capture_default_str();
  analyze->add_option("--window", args->window,
                      "interior window: a margin in mm from walls, floor and top, or x0,x1,y0,y1,z0,z1 "
                      "(default: two mean grain diameters, at most a third of the box; periodic sides keep their full width)");
  analyze->add_option("--slabs", args->slabs, "slabs of the porosity profiles")->capture_default_str();
  analyze->add_flag("--quiet", args->quiet, "no summary");

  return {analyze, [args] { return analyze_command(*args); }};
}

}  // namespace s3d::cli

// settle3d command-line tool. Only the public engine API (engine/include/settle3d) is used here.
// Exit codes: 0 done, 2 bad input (scene file, command-line value, pack file), 1 internal failure.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <future>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <sstream>
#include <vector>
#include <cmath>
#include <cstring>

#include "cli_checks.h"
#include "cli_parse.h"
#include "settle3d/analysis.h"
#include "settle3d/contacts.h"
#include "settle3d/diagenesis.h"
#include "settle3d/errors.h"
#include "settle3d/exports.h"
#include "settle3d/mesh.h"
#include "settle3d/output_folder.h"
#include "settle3d/pack_file.h"
#include "settle3d/properties.h"
#include "settle3d/render.h"
#include "settle3d/sections.h"
#include "settle3d/simulation.h"
#include "settle3d/version.h"

namespace fs = std::filesystem;
using s3d::cli::label_value;
using s3d::cli::parse_moduli;
using s3d::cli::parse_six;
using s3d::cli::split_list;
using s3d::cli::split_pairs;
using s3d::cli::whole_number;

namespace {

std::atomic<bool> g_stop{false};          // first Ctrl-C: stop after the grains in flight
std::atomic<bool> g_skip_viewers{false};  // second: the pack is saved, the viewer files are skipped
std::atomic<int> g_signals{0};

void say(const char* text) {  // async-signal-safe
  const ssize_t ignored = ::write(STDERR_FILENO, text, std::strlen(text));
  (void)ignored;
}

// SIGINT/SIGTERM during a run. The first stops settling after the grains in flight; the pack is
// then saved before anything else. The second skips the viewer files (pack.obj, pack.wrl) still
// to come. The third ends the program at once, without temporaries, saving nothing more.
extern "C" void on_signal(int) {
  const int n = g_signals.fetch_add(1) + 1;
  if (n == 1) {
    g_stop.store(true);
    say("\nsettle3d: stopping after the grains in flight; the pack is saved first "
        "(Ctrl-C again: skip the viewer files; a third time: quit, saving nothing more)\n");
  } else if (n == 2) {
    g_skip_viewers.store(true);
    say("\nsettle3d: the viewer files will be skipped; the pack is saved\n");
  } else {
    s3d::remove_unfinished_temporaries();
    say("\nsettle3d: quit\n");
    ::_exit(130);
  }
}

void prepare_output_dir(const fs::path& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw s3d::InputError(dir.string() + ": output path exists and is not a folder");
  fs::create_directories(dir, ec);
  if (ec) throw s3d::InputError(dir.string() + ": cannot create the output folder: " + ec.message());
}

// "3 files" / "1 file".
std::string count_files(std::size_t n) { return std::to_string(n) + (n == 1 ? " file" : " files"); }

struct RunArgs {
  std::string scene;
  std::string out_dir;
  std::string resume_dir;
  std::string on;  // deposit onto this pack
  std::int64_t seed = -1;
  std::int64_t max_grains = -1;
  int threads = 0;
  bool quiet = false;
  std::int64_t trace_grain = -1;
  std::string kernels = "batched";
  bool ray_bound = false;
  bool overwrite = false;
  std::string outputs = "auto";  // the viewer files (ViewerFiles)
};

// The viewer files `run` writes beside pack.s3d and report.json (always written): `--outputs`
// names them, or "auto": the paper's ASCII OBJ and VRML up to kAutoViewerGrains grains, none
// above (10^5 grains made 0.9 GB of them; `settle3d export` writes any of them later).
constexpr std::size_t kAutoViewerGrains = 20000;
struct ViewerFiles {
  bool automatic = false, obj = false, wrl = false, vtp = false;
};

ViewerFiles parse_outputs(const std::string& list) {
  ViewerFiles v;
  if (list == "auto") {
    v.automatic = true;
    return v;
  }
  if (list == "none") return v;
  for (const std::string& item : split_list(list)) {
    if (item == "obj") v.obj = true;
    else if (item == "wrl") v.wrl = true;
    else if (item == "vtp") v.vtp = true;
    else
      throw s3d::InputError("--outputs: '" + item + "' is not a viewer file (give obj, wrl, vtp as a list, none, or auto; "
                            "pack.s3d and report.json are always written)");
  }
  return v;
}

int cmd_run(const RunArgs& args) {
  ViewerFiles viewer = parse_outputs(args.outputs);
  const s3d::Scene scene = s3d::load_scene(args.scene);
  if (args.out_dir.empty() && args.resume_dir.empty())
    throw s3d::InputError("run: give the output folder with -o OUTDIR (or --resume OUTDIR)");
  if (!args.out_dir.empty() && !args.resume_dir.empty() && fs::path(args.out_dir) != fs::path(args.resume_dir))
    throw s3d::InputError("run: --resume writes into the folder it resumes; -o names another one");
  const fs::path out(args.resume_dir.empty() ? args.out_dir : args.resume_dir);
  // Shapes from files settle as their convex hulls (docs/grains.md): say what that adds.
  for (const s3d::GrainKind& kind : scene.grains) {
    const s3d::ShapeSummary& sum = kind.shape_summary;
    if (kind.shape.source != s3d::ShapeSource::file || args.quiet) continue;
    std::fprintf(stderr, "%s: %u shape(s) from %s, %llu-%llu triangles; the convex hull adds up to %.2f %% volume",
                 kind.key.c_str(), sum.shapes, kind.shape.file.string().c_str(),
                 static_cast<unsigned long long>(sum.min_triangles), static_cast<unsigned long long>(sum.max_triangles),
                 sum.hull_volume_added_percent);
    if (kind.shape.max_triangles > 0)
      std::fprintf(stderr, ", decimation removes up to %.2f %%", sum.decimation_volume_lost_percent);
    std::fprintf(stderr, "\n");
  }

  s3d::RunOptions options;
  if (args.seed >= 0) options.seed = static_cast<std::uint64_t>(args.seed);
  if (args.max_grains >= 0) options.max_grains = static_cast<std::uint64_t>(args.max_grains);
  s3d::Pack previous;
  if (!args.resume_dir.empty()) {
    const fs::path file = out / "pack.s3d";
    previous = s3d::read_pack_file(file);
    if (previous.scene.text != scene.text)
      throw s3d::InputError(file.string() + ": was made from another scene than " + args.scene +
                            " (a run resumes with the scene file it started from)");
    if (previous.stats.stop_reason != "interrupted")
      throw s3d::InputError(file.string() + ": that run is complete (stopped: " + previous.stats.stop_reason +
                            "); nothing to resume");
    if (options.seed && *options.seed != previous.scene.seed)
      throw s3d::InputError("run: --seed " + std::to_string(*options.seed) + " differs from the seed of " +
                            file.string() + " (" + std::to_string(previous.scene.seed) + ")");
    options.seed = previous.scene.seed;
    if (!options.max_grains) options.max_grains = previous.scene.max_grains;
    options.resume = &previous;
    options.on_name = file.string();
    if (!args.on.empty())
      throw s3d::InputError("run: --on with --resume: the pack in " + out.string() +
                            " already lies on its foundation; leave --on out");
  }
  s3d::Pack base;
  if (!args.on.empty()) {
    base = s3d::read_pack_file(args.on);
    options.on = &base;
    options.on_name = args.on;
  }
  // A folder holding an earlier run's pack (or what settle3d made from it) is not replaced
  // unless asked: a finished pack may be hours of settling, an interrupted one is resumable.
  s3d::OutputFolder folder(out, "run");
  if (args.resume_dir.empty()) {
    const std::vector<fs::path> earlier = folder.earlier_outputs();
    if (!earlier.empty() && !args.overwrite) {
      std::string what = "settle3d outputs (" + count_files(earlier.size()) + ", e.g. " +
                         earlier.front().lexically_relative(folder.dir()).string() + ")";
      std::string advice = "use another -o, or --overwrite to replace them";
      const fs::path pack_file = out / "pack.s3d";
      std::error_code ec;
      if (fs::is_regular_file(pack_file, ec)) {
        try {
          const s3d::Pack earlier_pack = s3d::read_pack_file(pack_file);
          what = "the pack of an earlier run (" + std::to_string(earlier_pack.grains.size()) + " grains, stopped: " +
                 earlier_pack.stats.stop_reason + ")";
          std::size_t others = 0;
          for (const fs::path& f : earlier)
            others += !(f.parent_path() == folder.dir() &&
                        (f.filename() == "pack.s3d" || f.filename() == "pack.obj" || f.filename() == "pack.wrl" ||
                         f.filename() == "report.json"));
          if (others > 0) what += " and " + count_files(others) + " settle3d made from it";
          if (earlier_pack.stats.stop_reason == "interrupted")
            advice = "continue it with `settle3d run SCENE --resume " + out.string() + "`, " + advice;
        } catch (const s3d::InputError&) {
          what = "a pack file of an earlier run (it does not read back)";
        }
      }
      throw s3d::InputError(out.string() + ": holds " + what + "; " + advice +
                            " (only files settle3d wrote are replaced)");
    }
  }
  options.threads = args.threads;
  if (const auto v = s3d::kernel_variant_named(args.kernels)) options.kernels = *v;  // CLI11 checked the name
  if (!s3d::kernel_variant_supported(options.kernels))
    throw s3d::InputError("run: --kernels " + args.kernels +
                          ": this CPU does not run that instruction set (use batched, its widest, or batched-sse2)");
  options.use_ray_bound = args.ray_bound;
  if (args.trace_grain >= 0) {
    options.trace_grain = static_cast<std::uint64_t>(args.trace_grain);
    options.trace = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  }
  options.stop = &g_stop;
  const bool progress = !args.quiet && ::isatty(STDERR_FILENO);
  if (progress) {
    // The time left from the rate the fill height rose at since this run's first line (a
    // resumed run or a deposit starts high): shown once the deposit has risen 5 % of the box.
    struct Start {
      bool set = false;
      double fill = 0.0, elapsed = 0.0;
    };
    const double box_height = scene.box_size[1];
    options.progress = [start = Start{}, box_height](const s3d::Progress& p) mutable {
      if (!start.set) start = {true, p.fill_height, p.elapsed_s};
      const double fill = std::clamp(p.fill_height, 0.0, box_height);
      char layer[48] = "";
      if (p.layers > 1) std::snprintf(layer, sizeof layer, "layer %u of %u | ", p.layer + 1, p.layers);
      char eta[48] = "";
      const double risen = fill - std::min(start.fill, box_height), spent = p.elapsed_s - start.elapsed;
      if (risen > 0.05 * box_height && spent > 0.0)
        std::snprintf(eta, sizeof eta, " | about %.0f s left", (box_height - fill) * spent / risen);
      std::fprintf(stderr, "\r  %s%llu grains settled (%llu dropped) | %.0f grains/s | box %.0f %% filled (%.3g of %.3g mm)%s   ",
                   layer, (unsigned long long)p.settled, (unsigned long long)p.generated,
                   p.elapsed_s > 0 ? double(p.settled) / p.elapsed_s : 0.0, 100.0 * fill / box_height, fill,
                   box_height, eta);
      std::fflush(stderr);
    };
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const s3d::ThreadLimit thread_limit(args.threads);  // settling and writing the files
  const s3d::Pack pack = s3d::run_scene(scene, options);
  if (progress) std::fprintf(stderr, "\n");

  // The resumable pack first: whatever comes after it (a second Ctrl-C, a full disk) cannot cost
  // the settled grains. Then the report and the viewer files, which a second Ctrl-C skips; the
  // viewer files are written while the pack is analysed (each write ends in an fsync, time the
  // others can use). get() passes on a failure.
  s3d::write_pack_file(pack, out / "pack.s3d");
  if (viewer.automatic) viewer.obj = viewer.wrl = pack.grains.size() <= kAutoViewerGrains;
  auto viewers = std::async(std::launch::async, [&] {
    try {
      if (viewer.obj && viewer.wrl) {
        s3d::write_viewer_files(pack, out / "pack.obj", out / "pack.wrl", &g_skip_viewers);
      } else {
        if (viewer.obj && !g_skip_viewers.load()) s3d::write_obj(pack, out / "pack.obj");
        if (viewer.wrl && !g_skip_viewers.load()) s3d::write_vrml(pack, out / "pack.wrl");
      }
      if (viewer.vtp && !g_skip_viewers.load()) s3d::write_vtp(pack, out / "pack.vtp");
      return !g_skip_viewers.load();
    } catch (const s3d::Cancelled&) {
      return false;
    }
  });
  const s3d::PackAnalysis analysis = s3d::analyze(pack);
  s3d::write_report(pack, analysis, out / "report.json");
  const bool viewer_files = viewers.get();
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  // Earlier outputs this pack makes stale go (all of them for a new pack: an old analysis/ must
  // not sit beside it; a resumed run's old viewer files too, when skipped this time).
  const std::vector<fs::path> removed = folder.finish(true);
  if (!args.quiet) {
    std::cout << s3d::summary(pack, analysis);
    std::string also;
    for (const auto& [on, name] : {std::pair{viewer.obj, "pack.obj"}, {viewer.wrl, "pack.wrl"}, {viewer.vtp, "pack.vtp"}})
      if (on) also += std::string(also.empty() ? "" : ", ") + name;
    std::cout << "pack:   " << (out / "pack.s3d").string();
    if (!viewer_files)
      std::cout << " (viewer files skipped: settle3d export --format obj / wrl / vtp writes them)\n";
    else if (!also.empty())
      std::cout << " (also " << also << "; a TetGen PLC: settle3d export --format poly)\n";
    else if (viewer.automatic)
      std::cout << " (no viewer files for " << pack.grains.size() << " grains, more than " << kAutoViewerGrains
                << ": --outputs obj,wrl,vtp or settle3d export writes them)\n";
    else
      std::cout << " (no viewer files: --outputs none)\n";
    std::cout << "report: " << (out / "report.json").string() << "\n";
    if (!removed.empty())
      std::cout << "removed " << count_files(removed.size()) << " of the earlier run (--overwrite)\n";
    std::cout.flush();
  }
  // Also with --quiet: the pack is not what the scene asked for (report.json keeps them too).
  for (const std::string& w : s3d::run_warnings(pack, analysis)) std::fprintf(stderr, "warning: %s\n", w.c_str());
  return pack.stats.stop_reason == "interrupted" ? 130 : 0;
}

int cmd_validate(const std::string& path) {
  const s3d::Scene scene = s3d::load_scene(path);
  std::size_t fractions = 0;
  for (const auto& g : scene.grains) fractions += g.fractions.size();
  std::cout << path << ": ok (" << scene.grains.size() << " grain type(s), " << fractions
            << " size class(es)" << (scene.layers.size() > 1 ? " in " + std::to_string(scene.layers.size()) + " layers" : "")
            << ", box " << scene.box_size[0] << " x " << scene.box_size[1] << " x "
            << scene.box_size[2] << " mm, refinement " << scene.refinement << ")\n";
  return 0;
}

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

int cmd_analyze(const AnalyzeArgs& args) {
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

struct ExportArgs {
  std::string pack, format, out;
  double voxel = 0.0;
  std::optional<int> pore_value;  // unset: the preset's, else 0
  std::string units, consumer, labels;
  bool raw_poly = false;
};

// A pack TetGen could not mesh is not a user's mistake (exit 2) nor an internal error: exit 1 with
// what each attempt ran into and what may help (the message of mesh_pack).
template <class Mesh>
std::optional<s3d::MeshResult> mesh_or_say_why(Mesh mesh) {
  try {
    return mesh();
  } catch (const s3d::InputError&) {
    throw;
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "settle3d: %s\n", e.what());
    return std::nullopt;
  }
}

int cmd_export(const ExportArgs& args) {
  const s3d::Pack pack = s3d::read_pack_file(args.pack);
  const fs::path out(args.out);
  if (!out.parent_path().empty()) prepare_output_dir(out.parent_path());
  const std::string& f = args.format;
  if (f != "poly" && args.raw_poly) throw s3d::InputError("export: --raw applies to --format poly only");
  if (f != "raw" && (args.voxel != 0.0 || !args.labels.empty() || args.pore_value || !args.units.empty() ||
                     !args.consumer.empty()))
    throw s3d::InputError("export: --voxel, --pore-value, --units, --for and --labels apply to --format raw only");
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
    throw s3d::InputError("export: unknown format \"" + f + "\" (obj, wrl, poly, stl, stla, vtp, raw, csv)");
  }
  return 0;
}

int cmd_render(const std::string& pack_path, const std::string& out, const std::string& view,
               const std::string& size) {
  const s3d::Pack pack = s3d::read_pack_file(pack_path);
  s3d::RenderOptions o;
  if (view == "iso") o.view = s3d::RenderOptions::View::iso;
  else if (view == "front") o.view = s3d::RenderOptions::View::front;
  else if (view == "side") o.view = s3d::RenderOptions::View::side;
  else if (view == "top") o.view = s3d::RenderOptions::View::top;
  else throw s3d::InputError("render: unknown view \"" + view + "\" (iso, front, side, top)");
  const auto x = size.find('x');
  try {
    if (x == std::string::npos) throw std::invalid_argument(size);
    std::size_t a = 0, b = 0;
    o.width = std::stoi(size.substr(0, x), &a);
    o.height = std::stoi(size.substr(x + 1), &b);
    if (a != x || b != size.size() - x - 1) throw std::invalid_argument(size);
  } catch (const std::exception&) {
    throw s3d::InputError("render: --size must be WIDTHxHEIGHT in pixels, got \"" + size + "\"");
  }
  const fs::path p(out);
  if (!p.parent_path().empty()) prepare_output_dir(p.parent_path());
  s3d::render_pack(pack, o, p);
  std::cout << "picture: " << p.string() << "\n";
  return 0;
}

int cmd_mesh(const std::string& pack_path, const std::string& out, std::optional<double> merge_radius,
             const std::string& tetgen_switches, const std::string& window, double time_limit_s,
             const std::string& surfaces, bool progress) {
  if (merge_radius && !(*merge_radius > 0.0))
    throw s3d::InputError("mesh: --merge-radius must be > 0 mm (leave it out for the default)");
  const s3d::Pack pack = s3d::read_pack_file(pack_path);
  const fs::path dir(out);
  s3d::OutputFolder folder(dir, "mesh");
  s3d::MeshOptions o;
  o.merge_radius_mm = merge_radius.value_or(0.0);
  o.tetgen_switches = tetgen_switches;
  if (!window.empty()) o.window = parse_six(window, "--window");
  o.tetgen_time_limit_s = time_limit_s;
  using Surfaces = s3d::MeshOptions::Surfaces;
  o.surfaces = surfaces == "exact" ? Surfaces::exact : surfaces == "steiner" ? Surfaces::steiner : Surfaces::automatic;
  if (progress || ::isatty(STDERR_FILENO))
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

struct DiagenesisArgs {
  std::string pack, out;
  s3d::DiagenesisOptions options;
  std::optional<double> quartz_cement, porosity, voxel;
  bool quiet = false, progress = false;
};

int cmd_diagenesis(DiagenesisArgs& args) {
  s3d::DiagenesisOptions& o = args.options;
  o.quartz_cement = args.quartz_cement;
  o.target_porosity = args.porosity;
  o.voxel_mm = args.voxel;
  const s3d::Pack pack = s3d::read_pack_file(args.pack);
  const s3d::DiagenesisPlan plan = s3d::plan_diagenesis(pack, o);  // refusals before any file is touched
  for (const std::string& w : plan.warnings) std::fprintf(stderr, "settle3d: warning: %s: %s\n", args.pack.c_str(), w.c_str());
  const fs::path dir(args.out);
  s3d::OutputFolder folder(dir, "diagenesis");
  if (!args.quiet)
    std::fprintf(stderr, "diagenesis: %llu x %llu x %llu voxels of %g mm, about %.2g GB\n",
                 (unsigned long long)plan.dims[0], (unsigned long long)plan.dims[1], (unsigned long long)plan.dims[2],
                 plan.voxel_mm, plan.memory_gb);
  if (args.progress || (!args.quiet && ::isatty(STDERR_FILENO)))
    o.progress = [](const std::string& stage) { std::fprintf(stderr, "diagenesis: %s\n", stage.c_str()); };
  const s3d::DiagenesisResult r = s3d::run_diagenesis(pack, o);
  s3d::write_diagenesis(pack, o, r, dir);
  folder.finish();
  if (!args.quiet) {
    std::cout << s3d::diagenesis_summary(r);
    std::cout << "written to " << dir.string()
              << " (diagenesis.raw/.mhd labels, diagenesis.json, section_{x,y,z}.png, profile_y.csv/png)\n";
  }
  return 0;
}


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

int cmd_properties(const PropertiesArgs& args) {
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
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  o.cancel = &g_stop;
  const s3d::ThreadLimit thread_limit(args.threads);
  s3d::PropertiesResult r;
  try {
    r = s3d::compute_properties(image, o);
  } catch (const s3d::Cancelled&) {
    if (progress) std::fprintf(stderr, "\n");
    std::fprintf(stderr, "settle3d: interrupted; nothing written\n");
    return 130;
  }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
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

int main(int argc, char** argv) {
  CLI::App app{"settle3d: builds artificial porous rock grain by grain (Bloecher & Zimmermann 2008)"};
  app.set_version_flag("--version", std::string("settle3d ") + s3d::kVersion);
  app.require_subcommand(1);

  RunArgs run_args;
  CLI::App* run = app.add_subcommand("run", "settle the grains of a scene and write pack + report");
  run->add_option("scene", run_args.scene, "scene file (TOML)")->required();
  run->add_option("-o,--out", run_args.out_dir, "output folder (created if missing)");
  run->add_option("--resume", run_args.resume_dir,
                  "continue the interrupted run in this folder (same scene file; writes into it)");
  run->add_option("--on", run_args.on,
                  "deposit onto this saved pack (same box origin and x, z size; the scene's layers go on top)");
  run->add_option("--seed", run_args.seed, "random seed (overrides [run] seed)")->check(s3d::cli::non_negative());
  run->add_option("--max-grains", run_args.max_grains, "stop after this many settled grains")
      ->check(s3d::cli::positive());
  run->add_option("--threads", run_args.threads, "worker threads (default: all cores)")
      ->check(CLI::Range(1, 1024));
  run->add_flag("--quiet", run_args.quiet, "no progress line and no summary");
  run->add_option("--outputs", run_args.outputs,
                  "viewer files beside pack.s3d and report.json: a list of obj, wrl, vtp (binary VTK, for ParaView), "
                  "none, or auto (obj,wrl up to 20000 grains, none above)")
      ->capture_default_str();
  run->add_flag("--overwrite", run_args.overwrite,
                "replace an earlier run's pack in the output folder, and remove what settle3d made from it "
                "(analysis/, meshes); files settle3d did not write are never touched");
  run->add_option("--kernels", run_args.kernels,
                  "contact kernels: batched (default: vectorised for the widest instruction set the CPU "
                  "has), batched-sse2, batched-avx2, batched-avx512, or reference (scalar, one pair at a time); the same "
                  "pack with each")
      ->check(CLI::IsMember({"batched", "batched-sse2", "batched-avx2", "batched-avx512", "reference"}))
      ->capture_default_str();
  run->add_flag("--ray-bound", run_args.ray_bound,
                "bound each vertical drop by Embree rays cast down before the kernels run (the same pack; "
                "off by default: it cost time at refinements 1-3 on the development machine, docs/performance.md)");
  run->add_option("--trace-grain", run_args.trace_grain,
                  "print every move of grain N (by drop order, from 0) and each jammed or capped grain")
      ->check(s3d::cli::non_negative());

  std::string validate_scene;
  CLI::App* validate = app.add_subcommand("validate", "check a scene file and exit");
  validate->add_option("scene", validate_scene, "scene file (TOML)")->required();

  AnalyzeArgs analyze_args;
  CLI::App* analyze = app.add_subcommand("analyze", "analyse a saved pack: porosities, thin sections, profiles, contacts");
  analyze->add_option("pack", analyze_args.pack, "pack file (pack.s3d)")->required();
  analyze->add_option("-o,--out", analyze_args.out_dir, "output folder (default: analysis/ beside the pack)");
  analyze->add_option("--sections", analyze_args.sections,
                      "cutting planes, AXIS=POSITION[,...]: percent of the box or mm from its origin corner")
      ->capture_default_str();
  analyze->add_option("--window", analyze_args.window,
                      "interior window: a margin in mm from walls, floor and top, or x0,x1,y0,y1,z0,z1 "
                      "(default: two mean grain diameters, at most a third of the box; periodic sides keep their full width)");
  analyze->add_option("--slabs", analyze_args.slabs, "slabs of the porosity profiles")->capture_default_str();
  analyze->add_flag("--quiet", analyze_args.quiet, "no summary");

  ExportArgs export_args;
  CLI::App* exp = app.add_subcommand("export", "write a saved pack in another format");
  exp->add_option("pack", export_args.pack, "pack file (pack.s3d)")->required();
  exp->add_option("--format", export_args.format,
                  "obj, wrl, poly (TetGen PLC, meshed by TetGen first to make sure), stl (binary), stla (ASCII), vtp, "
                  "raw (voxels), csv")
      ->required();
  exp->add_option("-o,--out", export_args.out, "output file (raw: base name, .raw and .mhd are written)")->required();
  exp->add_option("--voxel", export_args.voxel, "voxel size in mm (raw)");
  exp->add_flag("--raw", export_args.raw_poly,
                "poly: the grains' surfaces as they are, without the contact clean-up and the box (TetGen rejects it "
                "where grains touch)");
  exp->add_option("--pore-value", export_args.pore_value,
                  "value of pore voxels (grains get the other): 0 (default; pnextract) or 1 (PoreSpy)")
      ->check(CLI::IsMember({0, 1}));
  exp->add_option("--units", export_args.units,
                  "unit of ElementSpacing and Offset in the .mhd: mm (default), um or m; the header's Unit key "
                  "(metres per unit) tells pnextract")
      ->check(CLI::IsMember({"mm", "um", "m"}));
  exp->add_option("--for", export_args.consumer,
                  "preset for a consumer: pnextract (pore 0, um) or porespy (pore 1, m); --pore-value and "
                  "--units override it")
      ->check(CLI::IsMember({"pnextract", "porespy"}));
  exp->add_option("--labels", export_args.labels,
                  "also BASE_labels.raw/.mhd: grain (uint32, grain id + 1) or type (uint8, kind index + 1); 0 is pore")
      ->check(CLI::IsMember({"grain", "type"}));

  std::string render_pack_path, render_out, render_view = "iso", render_size = "1200x900";
  CLI::App* render = app.add_subcommand("render", "ray-traced picture of a saved pack");
  render->add_option("pack", render_pack_path, "pack file (pack.s3d)")->required();
  render->add_option("-o,--out", render_out, "PNG file")->required();
  render->add_option("--view", render_view, "iso, front, side or top")->capture_default_str();
  render->add_option("--size", render_size, "WIDTHxHEIGHT in pixels")->capture_default_str();

  std::string mesh_pack_path, mesh_out;
  std::optional<double> merge_radius;
  CLI::App* mesh = app.add_subcommand("mesh", "tetrahedral mesh of a saved pack (TetGen), grains as regions");
  mesh->add_option("pack", mesh_pack_path, "pack file (pack.s3d)")->required();
  mesh->add_option("-o,--out", mesh_out, "output folder")->required();
  mesh->add_option("--merge-radius", merge_radius,
                   "merge nodes of different grains closer than this, mm (default: 2 % of the smallest grain)");
  std::string tetgen_switches, mesh_window;
  mesh->add_option("--window", mesh_window,
                   "mesh only x0,x1,y0,y1,z0,z1 (mm): grains cut exactly by its planes, cut faces marked -2");
  double tetgen_time_limit = 600.0;
  mesh->add_option("--tetgen-time-limit", tetgen_time_limit,
                   "stop TetGen after this many seconds (a merge radius that takes longer counts as failed; 0: none)")
      ->capture_default_str()
      ->check(s3d::cli::non_negative());
  std::string mesh_surfaces = "auto";
  mesh->add_option("--surfaces", mesh_surfaces,
                   "auto: keep the cleaned surfaces exact (-Y, quality -q1.414), and if TetGen cannot at any radius, let it "
                   "split them with Steiner points (no -Y, no -q); exact or steiner: only that")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "exact", "steiner"}));
  mesh->add_option("--tetgen", tetgen_switches,
                   "TetGen switches added to the defaults pq1.414YAQ, e.g. a0.0001 (volume bound)");
  bool mesh_progress = false;
  mesh->add_flag("--progress", mesh_progress, "a line per attempt and stage on stderr, also when it is not a terminal");

  DiagenesisArgs dia;
  CLI::App* diag = app.add_subcommand(
      "diagenesis", "compaction, quartz cement and clay coat on a voxel image of a saved pack (docs/diagenesis.md)");
  diag->add_option("pack", dia.pack, "pack file (pack.s3d)")->required();
  diag->add_option("-o,--out", dia.out, "output folder")->required();
  diag->add_option("--compaction", dia.options.compaction,
                   "bulk-volume reduction by compaction, 0 to <1 (grain centres move down in proportion to height)")
      ->capture_default_str();
  diag->add_option("--quartz-cement", dia.quartz_cement, "quartz overgrowth volume, fraction of the bulk volume");
  diag->add_option("--porosity", dia.porosity, "or: the total porosity to reach with quartz cement (after compaction)");
  diag->add_option("--clay-coat", dia.options.clay_coat_mm, "pore-lining clay on every solid surface, thickness in mm")
      ->capture_default_str();
  diag->add_option("--voxel", dia.voxel, "voxel size in mm (default: 1/20 of the smallest grain's sieve diameter)");
  diag->add_option("--max-memory", dia.options.max_memory_gb, "refuse when the estimate exceeds this, GB")
      ->capture_default_str()
      ->check(s3d::cli::positive());
  diag->add_flag("--quiet", dia.quiet, "no summary");
  diag->add_flag("--progress", dia.progress,
                 "a line per stage and bisection step on stderr, also when it is not a terminal");
  diag->add_flag("--force", dia.options.force,
                 "go on with a pack that fills only part of its box (stopped by max_grains or an interrupt): the "
                 "empty part above the deposit then counts as pore space");


  PropertiesArgs prop;
  CLI::App* props = app.add_subcommand(
      "properties", "permeability, formation factor and thermal conductivity of a pack or a labelled image "
                    "(docs/petrophysics.md)");
  props->add_option("input", prop.input, "pack file (.s3d), diagenesis image or any MetaImage (.mhd) of uint8/uint16 labels")
      ->required();
  props->add_option("-o,--out", prop.out, "output folder (properties.json, fields)")->required();
  props->add_option("--compute", prop.compute,
                    "permeability, formation_factor, thermal, elastic (comma-separated; elastic is not in the default)")
      ->capture_default_str();
  props->add_option("--axes", prop.axes, "axes to drive the flow and the gradients along")->capture_default_str();
  props->add_option("--voxel", prop.voxel,
                    "voxel size, mm: a pack is voxelised at it (default: 1/20 of its smallest grain, as diagenesis); "
                    "an image's overrides its header")
      ->check(s3d::cli::positive());
  props->add_option("--window", prop.window,
                    "x0,x1,y0,y1,z0,z1: mm from the box's origin for a pack, voxel indices for an image");
  props->add_option("--pore-labels", prop.pore_labels, "labels that are pore space (default: those named pore; an "
                                                       "image without a label table: 0)");
  props->add_option("--labels", prop.labels, "names of an image's labels, e.g. 0=pore,1=quartz,2=clay (thermal needs them)");
  props->add_option("--boundary", prop.boundary,
                    "walls: a pressure drop (potential difference) between the two faces normal to the axis, no-slip "
                    "(insulating) sides; symmetry: mirror sides; periodic: the image repeats along every axis")
      ->capture_default_str()
      ->check(CLI::IsMember({"walls", "symmetry", "periodic"}));
  props->add_option("--tolerance", prop.tolerance, "relative residual of each solve")->capture_default_str();
  props->add_option("--max-iterations", prop.max_iterations, "per solve")->capture_default_str()->check(CLI::Range(1, 100000));
  props->add_option("--pore-fluid", prop.pore_fluid, "thermal: the fluid in the pores, water or air (or a name given a "
                                                     "--conductivity)")
      ->capture_default_str();
  props->add_option("--conductivity", prop.conductivity,
                    "thermal conductivities, W/m/K, e.g. quartz=7.7,clay=1.8 (defaults: quartz 7.7, feldspar 2.3, mica 2.0, "
                    "clay 1.8, water 0.6, air 0.026)");
  props->add_option("--clay-conductivity", prop.clay_conductivity,
                    "formation factor: the clay's conductivity relative to the brine's (default 0: insulating)")
      ->capture_default_str();
  props->add_option("--moduli", prop.moduli,
                    "elastic: BULK:SHEAR moduli in GPa per phase, e.g. clay=21:7 (defaults: quartz and quartz_cement 37:44, "
                    "feldspar 37.5:15, mica 52:30.9, clay 21:7, water 2.25:0)");
  props->add_option("--density", prop.density, "elastic: densities in g/cm3 per phase for the wave speeds, e.g. clay=2.58");
  props->add_flag("--saturated", prop.saturated,
                  "elastic: the pores hold the pore fluid (undrained) instead of being empty (dry)");
  props->add_flag("--force", prop.force, "elastic: also for a settled pack without cement (its moduli measure the voxel)");
  props->add_option("--max-memory", prop.max_memory_gb, "refuse an image whose estimate exceeds this, GB")
      ->capture_default_str()
      ->check(s3d::cli::positive());
  props->add_option("--threads", prop.threads, "worker threads (default: all cores)")->check(CLI::Range(1, 1024));
  props->add_flag("--fields", prop.fields, "also fields_<axis>.vti (velocity, pressure, potential) and velocity_<axis>.png");
  props->add_flag("--quiet", prop.quiet, "no progress line and no summary");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "settle3d: error: " << e.what() << "\n(run 'settle3d --help' for usage)\n";
    return 2;
  }

  try {
    if (*run) return cmd_run(run_args);
    if (*validate) return cmd_validate(validate_scene);
    if (*analyze) return cmd_analyze(analyze_args);
    if (*exp) return cmd_export(export_args);
    if (*render) return cmd_render(render_pack_path, render_out, render_view, render_size);
    if (*mesh)
      return cmd_mesh(mesh_pack_path, mesh_out, merge_radius, tetgen_switches, mesh_window, tetgen_time_limit,
                      mesh_surfaces, mesh_progress);
    if (*diag) return cmd_diagenesis(dia);
    if (*props) return cmd_properties(prop);
  } catch (const s3d::InputError& e) {
    std::cerr << "settle3d: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "settle3d: internal error: " << e.what() << "\n";
    return 1;
  }
  return 1;
}

// settle3d run: settle a scene into pack.s3d, report.json and the viewer files.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <future>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli_checks.h"
#include "cli_parse.h"
#include "command.h"
#include "interrupts.h"
#include "settle3d/analysis.h"
#include "settle3d/errors.h"
#include "settle3d/exports.h"
#include "settle3d/output_folder.h"
#include "settle3d/pack_file.h"
#include "settle3d/simulation.h"

namespace s3d::cli {
namespace {

namespace fs = std::filesystem;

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
// names them, or "auto": the binary PLY (~1.8 KB per grain at refinement 1, for ParaView and
// other mesh viewers), and the paper's ASCII OBJ and VRML as well up to kAutoViewerGrains grains (~8.5 KB
// per grain together; 10^5 grains made 0.9 GB of them). `settle3d export` writes any of them later.
constexpr std::size_t kAutoViewerGrains = 2000;
struct ViewerFiles {
  bool automatic = false, obj = false, wrl = false, vtp = false, ply = false;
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
    else if (item == "ply") v.ply = true;
    else
      throw s3d::InputError("--outputs: '" + item + "' is not a viewer file (give obj, wrl, vtp, ply as a list, none, or auto; "
                            "pack.s3d and report.json are always written)");
  }
  return v;
}

// Shapes from files settle as their convex hulls (docs/grains.md): say what that adds.
void say_shape_hulls(const Scene& scene) {
  for (const GrainKind& kind : scene.grains) {
    const ShapeSummary& sum = kind.shape_summary;
    if (kind.shape.source != ShapeSource::file) continue;
    std::fprintf(stderr, "%s: %u shape(s) from %s, %llu-%llu triangles; the convex hull adds up to %.2f %% volume",
                 kind.key.c_str(), sum.shapes, kind.shape.file.string().c_str(),
                 static_cast<unsigned long long>(sum.min_triangles), static_cast<unsigned long long>(sum.max_triangles),
                 sum.hull_volume_added_percent);
    if (kind.shape.max_triangles > 0)
      std::fprintf(stderr, ", decimation removes up to %.2f %%", sum.decimation_volume_lost_percent);
    std::fprintf(stderr, "\n");
  }
}

// A folder holding an earlier run's pack (or what settle3d made from it) is not replaced unless
// asked: a finished pack may be hours of settling, an interrupted one is resumable.
void refuse_earlier_outputs(const OutputFolder& folder, const fs::path& out) {
  const std::vector<fs::path> earlier = folder.earlier_outputs();
  if (earlier.empty()) return;
  std::string what = "settle3d outputs (" + count_files(earlier.size()) + ", e.g. " +
                     earlier.front().lexically_relative(folder.dir()).string() + ")";
  std::string advice = "use another -o, or --overwrite to replace them";
  const fs::path pack_file = out / "pack.s3d";
  std::error_code ec;
  if (fs::is_regular_file(pack_file, ec)) {
    try {
      const Pack earlier_pack = read_pack_file(pack_file);
      what = "the pack of an earlier run (" + std::to_string(earlier_pack.grains.size()) + " grains, stopped: " +
             stop_reason_name(earlier_pack.stats.stop_reason) + ")";
      std::size_t others = 0;
      for (const fs::path& f : earlier)
        others += !(f.parent_path() == folder.dir() &&
                    (f.filename() == "pack.s3d" || f.filename() == "pack.obj" || f.filename() == "pack.wrl" ||
                     f.filename() == "pack.vtp" || f.filename() == "pack.ply" || f.filename() == "report.json"));
      if (others > 0) what += " and " + count_files(others) + " settle3d made from it";
      if (earlier_pack.stats.stop_reason == StopReason::interrupted)
        advice = "continue it with `settle3d run SCENE --resume " + out.string() + "`, " + advice;
    } catch (const InputError&) {
      what = "a pack file of an earlier run (it does not read back)";
    }
  }
  throw InputError(out.string() + ": holds " + what + "; " + advice + " (only files settle3d wrote are replaced)");
}

// The progress line on a terminal, with the time left from the rate the fill height rose at
// since this run's first line (a resumed run or a deposit starts high): shown once the deposit
// has risen 5 % of the box.
std::function<void(const Progress&)> progress_line(double box_height) {
  struct Start {
    bool set = false;
    double fill = 0.0, elapsed = 0.0;
  };
  return [start = Start{}, box_height](const Progress& p) mutable {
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
                 p.elapsed_s > 0 ? double(p.settled) / p.elapsed_s : 0.0, 100.0 * fill / box_height, fill, box_height,
                 eta);
    std::fflush(stderr);
  };
}

// The run's settings from the command line; the pack read for --resume or --on is kept in
// `resumed` or `base`, which must outlive the run.
RunOptions run_options(const RunArgs& args, const fs::path& out, Pack& resumed, Pack& base) {
  RunOptions options;
  if (args.seed >= 0) options.seed = static_cast<std::uint64_t>(args.seed);
  if (args.max_grains >= 0) options.max_grains = static_cast<std::uint64_t>(args.max_grains);
  if (!args.resume_dir.empty()) {
    if (!args.on.empty())
      throw InputError("run: --on with --resume: the pack in " + out.string() +
                       " already lies on its foundation; leave --on out");
    // run_scene checks that it is the same scene, interrupted, with the same seed.
    resumed = read_pack_file(out / "pack.s3d");
    options.resume = &resumed;
    options.on_name = (out / "pack.s3d").string();
  }
  if (!args.on.empty()) {
    base = read_pack_file(args.on);
    options.on = &base;
    options.on_name = args.on;
  }
  options.threads = args.threads;
  if (const auto v = kernel_variant_named(args.kernels)) options.kernels = *v;  // CLI11 checked the name
  if (!kernel_variant_supported(options.kernels))
    throw InputError("run: --kernels " + args.kernels +
                     ": this CPU does not run that instruction set (use batched, its widest, or batched-sse2)");
  options.use_ray_bound = args.ray_bound;
  if (args.trace_grain >= 0) {
    options.trace_grain = static_cast<std::uint64_t>(args.trace_grain);
    options.trace = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  }
  options.stop = &Interrupts::stop;
  return options;
}

// The viewer files, written while the pack is analysed (each write ends in an fsync, time the
// others can use); a second Ctrl-C skips them. get() passes on a failure; false: skipped.
std::future<bool> write_viewer_files_async(const Pack& pack, const ViewerFiles& viewer, const fs::path& out) {
  return std::async(std::launch::async, [&pack, viewer, out] {
    const std::atomic<bool>& skip = Interrupts::skip_optional;
    try {
      if (viewer.obj && viewer.wrl) {
        write_viewer_files(pack, out / "pack.obj", out / "pack.wrl", &skip);
      } else {
        if (viewer.obj && !skip.load()) write_obj(pack, out / "pack.obj");
        if (viewer.wrl && !skip.load()) write_vrml(pack, out / "pack.wrl");
      }
      if (viewer.vtp && !skip.load()) write_vtp(pack, out / "pack.vtp");
      if (viewer.ply && !skip.load()) write_ply(pack, out / "pack.ply");
      return !skip.load();
    } catch (const Cancelled&) {
      return false;
    }
  });
}

void print_run_summary(const Pack& pack, const PackAnalysis& analysis, const ViewerFiles& viewer, bool viewer_files,
                       const fs::path& out, std::size_t removed) {
  std::cout << summary(pack, analysis);
  std::string also;
  for (const auto& [on, name] : {std::pair{viewer.obj, "pack.obj"}, {viewer.wrl, "pack.wrl"}, {viewer.vtp, "pack.vtp"},
                                 {viewer.ply, "pack.ply"}})
    if (on) also += std::string(also.empty() ? "" : ", ") + name;
  std::cout << "pack:   " << (out / "pack.s3d").string();
  if (!viewer_files)
    std::cout << " (viewer files skipped: settle3d export --format obj / wrl / vtp / ply writes them)\n";
  else if (!also.empty())
    std::cout << " (also " << also << "; a TetGen PLC: settle3d export --format poly)\n";
  else
    std::cout << " (no viewer files: --outputs none)\n";
  std::cout << "report: " << (out / "report.json").string() << "\n";
  if (removed > 0) std::cout << "removed " << count_files(removed) << " of the earlier run (--overwrite)\n";
  std::cout.flush();
}

int run(const RunArgs& args) {
  ViewerFiles viewer = parse_outputs(args.outputs);
  const Scene scene = load_scene(args.scene);
  if (args.out_dir.empty() && args.resume_dir.empty())
    throw InputError("run: give the output folder with -o OUTDIR (or --resume OUTDIR)");
  if (!args.out_dir.empty() && !args.resume_dir.empty() && fs::path(args.out_dir) != fs::path(args.resume_dir))
    throw InputError("run: --resume writes into the folder it resumes; -o names another one");
  const fs::path out(args.resume_dir.empty() ? args.out_dir : args.resume_dir);
  if (!args.quiet) say_shape_hulls(scene);
  Pack resumed, base;
  RunOptions options = run_options(args, out, resumed, base);
  OutputFolder folder(out, "run");
  if (args.resume_dir.empty() && !args.overwrite) refuse_earlier_outputs(folder, out);
  const bool progress = !args.quiet && ::isatty(STDERR_FILENO);
  if (progress) options.progress = progress_line(scene.box_size[1]);

  std::optional<InterruptScope> interrupts(std::in_place);
  const ThreadLimit thread_limit(args.threads);  // settling and writing the files
  const Pack pack = run_scene(scene, options);
  if (progress) std::fprintf(stderr, "\n");
  // The resumable pack first: whatever comes after it (a second Ctrl-C, a full disk) cannot cost
  // the settled grains. Then the report and the viewer files.
  write_pack_file(pack, out / "pack.s3d");
  if (viewer.automatic) {
    viewer.ply = true;
    viewer.obj = viewer.wrl = pack.grains.size() <= kAutoViewerGrains;
  }
  std::future<bool> viewers = write_viewer_files_async(pack, viewer, out);
  const PackAnalysis analysis = analyze(pack);
  write_report(pack, analysis, out / "report.json");
  const bool viewer_files = viewers.get();
  interrupts.reset();
  // Earlier outputs this pack makes stale go (all of them for a new pack: an old analysis/ must
  // not sit beside it; a resumed run's old viewer files too, when skipped this time).
  const std::vector<fs::path> removed = folder.finish(true);
  if (!args.quiet) print_run_summary(pack, analysis, viewer, viewer_files, out, removed.size());
  // Also with --quiet: the pack is not what the scene asked for (report.json keeps them too).
  for (const std::string& w : run_warnings(pack, analysis)) std::fprintf(stderr, "warning: %s\n", w.c_str());
  return pack.stats.stop_reason == StopReason::interrupted ? 130 : 0;
}

}  // namespace

Command add_run_command(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* run = app.add_subcommand("run", "settle the grains of a scene and write pack + report");
  run->add_option("scene", args->scene, "scene file (TOML)")->required();
  run->add_option("-o,--out", args->out_dir, "output folder (created if missing)");
  run->add_option("--resume", args->resume_dir,
                  "continue the interrupted run in this folder (same scene file; writes into it)");
  run->add_option("--on", args->on,
                  "deposit onto this saved pack (same box origin and x, z size; the scene's layers go on top)");
  run->add_option("--seed", args->seed, "random seed (overrides [run] seed)")->check(s3d::cli::non_negative());
  run->add_option("--max-grains", args->max_grains, "stop after this many settled grains")
      ->check(s3d::cli::positive());
  run->add_option("--threads", args->threads, "worker threads (default: all cores)")
      ->check(CLI::Range(1, 1024));
  run->add_flag("--quiet", args->quiet, "no progress line and no summary");
  run->add_option("--outputs", args->outputs,
                  "viewer files beside pack.s3d and report.json: a list of obj, wrl, vtp (binary VTK, for ParaView), "
                  "ply (binary PLY, for ParaView and other mesh viewers), none, or auto (ply, and obj,wrl up to 2000 grains)")
      ->capture_default_str();
  run->add_flag("--overwrite", args->overwrite,
                "replace an earlier run's pack in the output folder, and remove what settle3d made from it "
                "(analysis/, meshes); files settle3d did not write are never touched");
  run->add_option("--kernels", args->kernels,
                  "contact kernels: batched (default: vectorised for the widest instruction set the CPU "
                  "has), batched-sse2, batched-avx2, batched-avx512, or reference (scalar, one pair at a time); the same "
                  "pack with each")
      ->check(CLI::IsMember({"batched", "batched-sse2", "batched-avx2", "batched-avx512", "reference"}))
      ->capture_default_str();
  run->add_flag("--ray-bound", args->ray_bound,
                "bound each vertical drop by Embree rays cast down before the kernels run (the same pack; "
                "off by default: it cost time at refinements 1-3 on the development machine, docs/performance.md)");
  run->add_option("--trace-grain", args->trace_grain,
                  "print every move of grain N (by drop order, from 0) and each jammed or capped grain")
      ->check(s3d::cli::non_negative());

  return {run, [args] { return s3d::cli::run(*args); }};
}

}  // namespace s3d::cli

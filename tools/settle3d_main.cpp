// settle3d command-line tool. Only the public engine API (engine/include/settle3d) is used here.
// Exit codes: 0 done, 2 bad input (scene file, command-line value, pack file), 1 internal failure.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>

#include "settle3d/analysis.h"
#include "settle3d/errors.h"
#include "settle3d/exports.h"
#include "settle3d/pack_file.h"
#include "settle3d/simulation.h"
#include "settle3d/version.h"

namespace fs = std::filesystem;

namespace {

std::atomic<bool> g_stop{false};

// First SIGINT/SIGTERM: stop after the grains in flight and write what has settled. A second
// one ends the program at once (the default action is restored).
extern "C" void on_signal(int sig) {
  g_stop.store(true);
  std::signal(sig, SIG_DFL);
}

void prepare_output_dir(const fs::path& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw s3d::InputError(dir.string() + ": output path exists and is not a folder");
  fs::create_directories(dir, ec);
  if (ec) throw s3d::InputError(dir.string() + ": cannot create the output folder: " + ec.message());
}

struct RunArgs {
  std::string scene;
  std::string out_dir;
  std::string resume_dir;
  std::int64_t seed = -1;
  std::int64_t max_grains = -1;
  int threads = 0;
  bool quiet = false;
  std::int64_t trace_grain = -1;
};

int cmd_run(const RunArgs& args) {
  const s3d::Scene scene = s3d::load_scene(args.scene);
  if (args.out_dir.empty() && args.resume_dir.empty())
    throw s3d::InputError("run: give the output folder with -o OUTDIR (or --resume OUTDIR)");
  if (!args.out_dir.empty() && !args.resume_dir.empty() && fs::path(args.out_dir) != fs::path(args.resume_dir))
    throw s3d::InputError("run: --resume writes into the folder it resumes; -o names another one");
  const fs::path out(args.resume_dir.empty() ? args.out_dir : args.resume_dir);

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
  }
  prepare_output_dir(out);
  options.threads = args.threads;
  if (args.trace_grain >= 0) options.trace_grain = static_cast<std::uint64_t>(args.trace_grain);
  options.stop = &g_stop;
  const bool progress = !args.quiet && ::isatty(STDERR_FILENO);
  if (progress) {
    options.progress = [&](const s3d::Progress& p) {
      std::fprintf(stderr, "\r  %llu grains settled (%llu dropped) | %.0f grains/s | fill %.3f of %.3g mm   ",
                   (unsigned long long)p.settled, (unsigned long long)p.generated,
                   p.elapsed_s > 0 ? double(p.settled) / p.elapsed_s : 0.0, p.fill_height,
                   scene.box_size[1]);
      std::fflush(stderr);
    };
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const s3d::Pack pack = s3d::run_scene(scene, options);
  if (progress) std::fprintf(stderr, "\n");
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);

  const s3d::PackAnalysis analysis = s3d::analyze(pack);
  s3d::write_pack_file(pack, out / "pack.s3d");
  s3d::write_obj(pack, out / "pack.obj");
  s3d::write_vrml(pack, out / "pack.wrl");
  s3d::write_poly(pack, out / "pack.poly");
  s3d::write_report(pack, analysis, out / "report.json");
  if (!args.quiet) {
    std::cout << s3d::summary(pack, analysis);
    std::cout << "pack:   " << (out / "pack.s3d").string() << " (also pack.obj, pack.wrl, pack.poly)\n";
    std::cout << "report: " << (out / "report.json").string() << "\n";
  }
  return pack.stats.stop_reason == "interrupted" ? 130 : 0;
}

int cmd_validate(const std::string& path) {
  const s3d::Scene scene = s3d::load_scene(path);
  std::size_t fractions = 0;
  for (const auto& g : scene.grains) fractions += g.fractions.size();
  std::cout << path << ": ok (" << scene.grains.size() << " grain type(s), " << fractions
            << " size class(es), box " << scene.box_size[0] << " x " << scene.box_size[1] << " x "
            << scene.box_size[2] << " mm, refinement " << scene.refinement << ")\n";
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
  run->add_option("--seed", run_args.seed, "random seed (overrides [run] seed)")->check(CLI::NonNegativeNumber);
  run->add_option("--max-grains", run_args.max_grains, "stop after this many settled grains")
      ->check(CLI::PositiveNumber);
  run->add_option("--threads", run_args.threads, "worker threads (default: all cores)")
      ->check(CLI::Range(1, 1024));
  run->add_flag("--quiet", run_args.quiet, "no progress line and no summary");
  run->add_option("--trace-grain", run_args.trace_grain,
                  "print every move of grain N (by drop order, from 0) and each jammed or capped grain")
      ->check(CLI::NonNegativeNumber);

  std::string validate_scene;
  CLI::App* validate = app.add_subcommand("validate", "check a scene file and exit");
  validate->add_option("scene", validate_scene, "scene file (TOML)")->required();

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
  } catch (const s3d::InputError& e) {
    std::cerr << "settle3d: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "settle3d: internal error: " << e.what() << "\n";
    return 1;
  }
  return 1;
}

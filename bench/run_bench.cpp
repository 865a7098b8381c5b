// Whole runs: grains per second for the paper's models, and what the accuracy and preselection
// knobs cost. Each case settles a fixed number of grains of a scene from scenes/ (so the rate is
// comparable across variants) and reports the analysis figures beside the time, because a faster
// variant is only worth having if it builds the same pack.
#include <benchmark/benchmark.h>

#include <string>

#include "settle3d/analysis.h"
#include "settle3d/simulation.h"

namespace {

s3d::Scene scene_file(const std::string& name) {
  return s3d::load_scene(std::string(SETTLE3D_SCENES) + "/" + name);
}

void report(benchmark::State& state, const s3d::Pack& pack, std::uint64_t settled) {
  const s3d::PackAnalysis a = s3d::analyze(pack);
  state.counters["grains_per_s"] = benchmark::Counter(double(settled), benchmark::Counter::kIsRate);
  state.counters["porosity"] = a.porosity_total;
  state.counters["grains"] = double(pack.grains.size());
}

// Translation-only quartz medium sand, refinement level as the argument.
void BM_TranslationRefinement(benchmark::State& state) {
  s3d::Scene scene = scene_file("quartz_medium_t.toml");
  scene.refinement = static_cast<int>(state.range(0));
  s3d::RunOptions options;
  options.threads = 1;
  std::uint64_t settled = 0;
  s3d::Pack pack;
  for (auto _ : state) {
    pack = s3d::run_scene(scene, options);
    settled += pack.grains.size();
  }
  report(state, pack, settled);
}
BENCHMARK(BM_TranslationRefinement)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

// Embree ray bound on (1) or off (0), on a larger translation-only pack.
void BM_TranslationRayBound(benchmark::State& state) {
  s3d::Scene scene = scene_file("quartz_fine_medium_t.toml");
  s3d::RunOptions options;
  options.threads = 1;
  options.use_ray_bound = state.range(0) != 0;
  std::uint64_t settled = 0;
  s3d::Pack pack;
  for (auto _ : state) {
    pack = s3d::run_scene(scene, options);
    settled += pack.grains.size();
  }
  report(state, pack, settled);
}
BENCHMARK(BM_TranslationRayBound)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();

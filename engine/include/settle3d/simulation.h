// Running a scene: scene -> grain stream -> pathway -> settled store -> Pack.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "settle3d/kernel_variant.h"
#include "settle3d/pack.h"
#include "settle3d/scene.h"

namespace s3d {

struct Progress {
  std::uint64_t settled = 0;
  std::uint64_t generated = 0;
  double fill_height = 0.0;  // highest settled point above the floor, mm
  double elapsed_s = 0.0;
  std::uint32_t layer = 0, layers = 1;  // the layer being deposited (from 0) of the scene's
};

// At most `threads` worker threads (0: all cores) for every parallel stage of the engine
// (settling, analysis, exports) while it lives: `settle3d run --threads N` holds one for the whole
// command, so N also bounds writing the pack's files.
class ThreadLimit {
 public:
  explicit ThreadLimit(int threads);
  ~ThreadLimit();
  ThreadLimit(const ThreadLimit&) = delete;
  ThreadLimit& operator=(const ThreadLimit&) = delete;

 private:
  struct Control;
  std::unique_ptr<Control> control_;
};

struct RunOptions {
  std::optional<std::uint64_t> seed;        // overrides [run] seed
  std::optional<std::uint64_t> max_grains;  // overrides [run] max_grains
  int threads = 0;                          // 0: all cores
  // Embree preselection for the vertical drop: rays cast down from the falling grain bound its
  // drop before the kernels run. The same pack either way; off by default, since on the 2-core
  // development machine it cost time at refinements 1-3 (docs/performance.md, "Preselection").
  bool use_ray_bound = false;
  // The rotation sweep tries small angles first, with only the parts of the grain that can meet
  // a neighbour by then (docs/performance.md). The same pack either way; off only for tests and
  // benchmarks.
  bool sweep_first_try = true;
  KernelVariant kernels = KernelVariant::batched;
  // Diagnostics: every move of the grain with this stream index, and a line for each grain that
  // is jammed or stopped by the step cap, as lines of text (no newline) to `trace`, in stream
  // order and once per grain (a grain settled again after a conflict reports only the run that
  // counts). Called with no other call to it running; nothing is traced when it is empty.
  std::optional<std::uint64_t> trace_grain;
  std::function<void(const std::string& line)> trace;
  // Called from the simulating thread about every progress_interval_s; keep it cheap.
  std::function<void(const Progress&)> progress;
  double progress_interval_s = 0.5;
  // Set (e.g. by a signal handler) to stop after the grains in flight; the pack so far is
  // returned, with stop_reason "interrupted".
  const std::atomic<bool>* stop = nullptr;
  // Continue an interrupted run: its grains, counters and place in the grain stream; the result
  // is the pack an uninterrupted run gives. InputError (naming on_name) unless the pack is
  // interrupted, made from this scene's text and, when a seed is given, with that seed; the run
  // takes its seed, and its max_grains unless one is given.
  const Pack* resume = nullptr;
  // Deposit the scene onto this finished pack (`settle3d run --on PACK`): its grains stay as they
  // lie, the scene's layers go on top (stack_scenes checks the box; InputError naming on_name).
  // A resumed run needs no `on`: its pack knows its foundation.
  const Pack* on = nullptr;
  std::string on_name = "pack.s3d";  // the pack's file, for messages
};

Pack run_scene(const Scene& scene, const RunOptions& options = {});

}  // namespace s3d

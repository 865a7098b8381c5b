// Speculative parallel settling, deterministic.
//
// Grains must settle in stream order: each lands on the ones before it. The scheduler keeps a
// window of grains in flight; worker threads settle them in parallel, each against a snapshot of
// the settled store (the grains committed when it started), while one thread at a time commits
// finished grains in stream order. A grain is committed only if no grain committed since its
// snapshot lies in a region its pathway depended on (its query log, grid_view.h); then its result
// is exactly the sequential one. Otherwise it is settled again against the newer store. So the
// pack is the sequential pack, bit for bit, whatever the thread count and the timing; only the
// amount of repeated work depends on them.
//
// There is no barrier between rounds: a worker that finishes a grain commits whatever is ready at
// the front of the window, refills the window and takes the next grain that needs settling, so a
// slow grain holds up the commits behind it but not the work. Of the grains that need settling
// it takes the first whose drop point is not close to that of a grain ahead of it still in
// flight (one that would probably land on the other and be settled again), else the first. The window adapts: it shrinks by
// the thread count on a conflict and grows by it after a window's worth of grains committed
// without one (a wide box of small grains keeps it wide, a narrow one of large grains small).
// With one thread the window is one grain: plain sequential settling.
//
// A layer change (the client's commit says a layer is full and the next one begins) discards the
// grains in flight behind the committed one: they were drawn from the finished layer's stream.
// No new grain starts until the running ones are finished; then the window refills from the
// client's new stream.
//
// Maintenance that readers must not see half done (the Embree ray index's rebuild) runs drained:
// no new grain is started until the ones in flight are finished, then it runs alone.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "falling_grain.h"
#include "grain_stream.h"
#include "grid_view.h"
#include "pathway.h"
#include "settled_store.h"

namespace s3d {

// One grain in flight.
struct Slot {
  GrainSpec spec;
  std::optional<FallingGrain> grain;
  PathwayResult path;
  QueryLog log;
  std::vector<std::string> trace;  // diagnostics of its pathway (RunOptions::trace)
  std::uint32_t snapshot = 0;  // settled against grains [0, snapshot)
  enum class State { pending, running, done } state = State::pending;
};

// What a commit means for the run.
enum class CommitResult {
  next,       // go on with the grains in flight
  new_layer,  // a layer is full: drop the grains in flight, draw again from the next layer
  over,       // the run is over (box full, grain cap)
};

// What the run loop provides. The scheduler calls next_grain, commit, maintain and progress with
// its lock held (one at a time, in stream order where that matters), settle without it.
class SettlingClient {
 public:
  virtual ~SettlingClient() = default;
  virtual GrainSpec next_grain() = 0;
  virtual void settle(Slot& slot, int worker) = 0;
  // Commits a finished grain.
  virtual CommitResult commit(Slot& slot) = 0;
  virtual bool stop_requested() const = 0;
  virtual bool maintenance_due() const = 0;
  virtual void maintain() = 0;
  virtual void progress() = 0;
};

class SpeculativeScheduler {
 public:
  // Box size in x and z, for the periodic images of the conflict test.
  SpeculativeScheduler(int threads, const SettledStore& store, bool periodic, Vec3 box_size);

  // Settles until the client ends the run or a stop is requested.
  void run(SettlingClient& client);

  std::uint64_t resettled() const { return resettled_; }

 private:
  void work(SettlingClient& client, int worker);
  void advance(SettlingClient& client);
  bool conflicts(const Slot& slot) const;
  bool likely_meet(const Slot& later, const Slot& earlier) const;
  Slot* next_to_settle();

  // Tuned on medium sand at refinement 2 (431 grains), the 0.063-0.63 mm tr model and 1000
  // near-spheres, 2 threads: resettled 94 -> 93, 198 -> 31, 38 -> 4 against always taking the
  // first pending grain; 1.5 and 2 were close, 6 is no better than none (docs/performance.md).
  static constexpr double kLikelyReach = 3.0;

  const int threads_;
  const SettledStore& store_;
  const bool periodic_;
  const Vec3 box_size_;
  const std::size_t window_min_, window_max_;
  std::size_t window_;
  std::size_t clean_commits_ = 0;  // since the window last changed

  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<Slot> flight_;  // stream order; references stay valid at both ends
  int running_ = 0;
  bool over_ = false, draining_ = false;
  bool changing_layer_ = false;  // in-flight grains are stale: wait for the running ones, then drop them
  std::uint64_t resettled_ = 0;
};

}  // namespace s3d

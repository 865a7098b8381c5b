#include "speculative_scheduler.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>

#include "kernels/periodic_images.h"

namespace s3d {

SpeculativeScheduler::SpeculativeScheduler(int threads, const SettledStore& store, bool periodic, Vec3 box_size)
    : threads_(std::max(1, threads)),
      store_(store),
      periodic_(periodic),
      box_size_(box_size),
      window_min_(threads_ > 1 ? static_cast<std::size_t>(threads_ + 1) : 1),
      window_max_(threads_ > 1 ? static_cast<std::size_t>(8 * threads_) : 1),
      window_(threads_ > 1 ? static_cast<std::size_t>(2 * threads_) : 1) {}

void SpeculativeScheduler::run(SettlingClient& client) {
  if (threads_ == 1) {
    work(client, 0);
    return;
  }
  // One long-lived loop per thread. A single loop can finish the run on its own (it settles and
  // commits), so the run is correct however the arena schedules them.
  tbb::task_arena arena(threads_);
  arena.execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<int>(0, threads_, 1), [&](const tbb::blocked_range<int>& r) {
          for (int w = r.begin(); w != r.end(); ++w) work(client, w);
        },
        tbb::simple_partitioner());
  });
}

// Does a grain committed since the slot's snapshot meet a region its pathway depended on? Then
// its result may differ from the sequential one and it must be settled again.
bool SpeculativeScheduler::conflicts(const Slot& slot) const {
  const kern::PeriodicImages images = kern::periodic_images(box_size_.x, box_size_.z, periodic_);
  for (std::uint32_t id = slot.snapshot, end = store_.size(); id < end; ++id) {
    const Aabb& b = store_.grain(id).bounds;
    for (int k = 0; k < images.count; ++k) {
      const Aabb image = b.translated(images.shift[k]);
      for (const Aabb& q : slot.log)
        if (image.overlaps(q)) return true;
    }
  }
  return false;
}

// Would `later` probably meet `earlier`, which is in flight ahead of it? Their drop points are
// close: nearer horizontally (periodic images included) than kLikelyReach x the sum of their
// bounding radii, room for both to roll a little. Only a guess for choosing what to settle
// next; commit's conflict test decides.
bool SpeculativeScheduler::likely_meet(const Slot& later, const Slot& earlier) const {
  const double reach = kLikelyReach * (later.spec.prototype.bounding_radius + earlier.spec.prototype.bounding_radius);
  double dx = std::fabs(later.spec.x - earlier.spec.x), dz = std::fabs(later.spec.z - earlier.spec.z);
  if (periodic_) {
    dx = std::min(dx, box_size_.x - dx);
    dz = std::min(dz, box_size_.z - dz);
  }
  return dx * dx + dz * dz < reach * reach;
}

// The next grain to settle: the first pending one that will probably not land on a grain ahead of
// it that is still in flight (settled now it would most likely be settled again once that one
// commits), else the first pending one. The front grain depends on nothing in flight, so a grain
// sent back by a conflict is always taken first.
Slot* SpeculativeScheduler::next_to_settle() {
  Slot* first = nullptr;
  for (auto it = flight_.begin(); it != flight_.end(); ++it) {
    if (it->state != Slot::State::pending) continue;
    if (!first) first = &*it;
    if (std::none_of(flight_.begin(), it, [&](const Slot& earlier) { return likely_meet(*it, earlier); })) return &*it;
  }
  return first;
}

// With the lock held: commit what is ready at the front, resize and refill the window, run due
// maintenance once nothing is in flight.
void SpeculativeScheduler::advance(SettlingClient& client) {
  if (!over_ && client.stop_requested()) over_ = true;
  while (!over_ && !changing_layer_ && !flight_.empty() && flight_.front().state == Slot::State::done) {
    Slot& front = flight_.front();
    if (conflicts(front)) {
      front.state = Slot::State::pending;
      ++resettled_;
      window_ = std::max(window_min_, window_ > window_min_ + threads_ ? window_ - threads_ : window_min_);
      clean_commits_ = 0;
      break;
    }
    const CommitResult result = client.commit(front);
    flight_.pop_front();
    if (result == CommitResult::over) over_ = true;
    if (result == CommitResult::new_layer) changing_layer_ = true;
    if (++clean_commits_ >= window_) {
      window_ = std::min(window_max_, window_ + threads_);
      clean_commits_ = 0;
    }
    if (client.maintenance_due()) draining_ = true;
  }
  if (changing_layer_ && running_ == 0) {
    flight_.clear();  // nothing runs, so no worker holds a slot
    changing_layer_ = false;
  }
  if (draining_ && running_ == 0) {
    client.maintain();
    draining_ = false;
  }
  while (!over_ && !draining_ && !changing_layer_ && flight_.size() < window_) flight_.emplace_back().spec = client.next_grain();
  client.progress();
}

void SpeculativeScheduler::work(SettlingClient& client, int worker) {
  std::unique_lock lock(mutex_);
  for (;;) {
    advance(client);
    if (over_ && running_ == 0) break;
    Slot* slot = over_ || draining_ || changing_layer_ ? nullptr : next_to_settle();
    if (!slot) {
      changed_.wait(lock);
      continue;
    }
    slot->state = Slot::State::running;
    slot->snapshot = store_.size();
    ++running_;
    lock.unlock();
    client.settle(*slot, worker);
    lock.lock();
    slot->state = Slot::State::done;
    --running_;
    changed_.notify_all();
  }
  changed_.notify_all();
}

}  // namespace s3d

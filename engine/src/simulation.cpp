// The run loop: scene -> grain stream -> pathway -> settled store (-> Pack for analysis/exports).
#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/info.h>

#include <algorithm>
#include <chrono>
#include <deque>
#include <memory>
#include <optional>
#include <cmath>
#include <cstdio>

#include "falling_grain.h"
#include "finite_volume_grid.h"
#include "grain_library.h"
#include "grain_stream.h"
#include "pathway.h"
#include "ray_index.h"
#include "settle3d/simulation.h"
#include "settled_store.h"
#include "vertical_drop.h"

namespace s3d {
namespace {

Pack make_pack(const Scene& scene, const SettledStore& store, RunStats stats) {
  Pack pack;
  pack.scene = scene;
  pack.vertices_per_grain = store.vertices_per_grain();
  for (const Triangle& t : store.topology().triangles) pack.triangles.push_back({t.v[0], t.v[1], t.v[2]});
  pack.grains.reserve(store.size());
  pack.vertices.reserve(store.size() * store.vertices_per_grain() * 3);
  for (std::uint32_t g = 0; g < store.size(); ++g) {
    const SettledGrain& s = store.grain(g);
    PackGrain p;
    p.kind = s.kind;
    p.fraction = s.fraction;
    p.stream_index = s.stream_index;
    p.class_id = s.class_id;
    p.sieve_diameter = s.sieve_diameter;
    p.bounding_radius = s.bounding_radius;
    p.volume = s.volume;
    p.area = s.area;
    p.mass_g = s.mass_g;
    p.max_diameter = s.max_diameter;
    p.cg = {s.cg.x, s.cg.y, s.cg.z};
    p.orientation = {s.orientation.w(), s.orientation.x(), s.orientation.y(), s.orientation.z()};
    p.steps = s.steps;
    pack.grains.push_back(p);
    const auto xs = store.xs(g), ys = store.ys(g), zs = store.zs(g);
    for (std::uint32_t i = 0; i < store.vertices_per_grain(); ++i) {
      pack.vertices.push_back(xs[i]);
      pack.vertices.push_back(ys[i]);
      pack.vertices.push_back(zs[i]);
    }
  }
  pack.stats = std::move(stats);
  return pack;
}

}  // namespace

Pack run_scene(const Scene& input, const RunOptions& options) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  Scene scene = input;
  if (options.seed) scene.seed = *options.seed;
  if (options.max_grains) scene.max_grains = *options.max_grains;
  const int threads = options.threads > 0 ? options.threads : tbb::info::default_concurrency();
  tbb::global_control parallelism(tbb::global_control::max_allowed_parallelism, threads);

  const GrainLibrary library(scene);
  SettledStore store(library.topology);
  const Vec3 origin{scene.box_origin[0], scene.box_origin[1], scene.box_origin[2]};
  const Vec3 size{scene.box_size[0], scene.box_size[1], scene.box_size[2]};
  const double box_top = origin.y + size.y;
  // Cells one largest grain across; the grid reaches a few grains above the box top, where the
  // last grains of a full box settle.
  FiniteVolumeGrid grid(origin, size, size.y + 4.0 * library.largest_diameter,
                        std::max(library.largest_diameter, 1e-3 * std::max(size.x, size.z)),
                        scene.sides == SidesMode::periodic);
  RayIndex rays(store, origin);
  GrainStream stream(scene, library);
  const bool periodic = scene.sides == SidesMode::periodic;

  // One worker per thread: its own drop, pathway (contact finder, sweep) and scratch buffers.
  // They only read the store, the grid and the ray index, which change between batches only.
  struct Worker {
    VerticalDrop drop;
    Pathway pathway;
    QueryLog log;
    Worker(const Scene& s, const SettledStore& st, const FiniteVolumeGrid& g, const RayIndex* r,
           double floor_y, std::optional<std::uint64_t> trace, KernelVariant kernels)
        : drop(st, g, r, floor_y, kernels), pathway(s, st, g, drop, trace, kernels) {
      pathway.log_queries(&log);
    }
  };
  auto make_worker = [&] {
    return std::make_unique<Worker>(scene, store, grid, options.use_ray_bound ? &rays : nullptr, origin.y,
                                    options.trace_grain, options.kernels);
  };
  tbb::enumerable_thread_specific<std::unique_ptr<Worker>> workers(make_worker);

  // A slot: one grain in flight, settled against the store as it was at `snapshot` grains.
  struct Slot {
    GrainSpec spec;
    std::optional<FallingGrain> grain;
    PathwayResult path;
    QueryLog log;
    std::size_t snapshot = 0;
    bool dirty = true;  // not settled yet, or settled against a store that has changed under it
  };
  auto settle = [&](Slot& slot, Worker& w) {
    slot.grain.emplace(slot.spec, library.topology);
    w.log.clear();
    slot.path = w.pathway.run(*slot.grain);
    slot.log.swap(w.log);
    slot.dirty = false;
  };
  // Does a grain settled since the slot's snapshot meet a region its pathway depended on? Then
  // its result may differ from the sequential one and it must be settled again.
  auto conflicts = [&](const Slot& slot) {
    for (std::size_t id = slot.snapshot; id < store.size(); ++id) {
      const Aabb& b = store.grain(static_cast<std::uint32_t>(id)).bounds;
      for (int di = periodic ? -1 : 0; di <= (periodic ? 1 : 0); ++di)
        for (int dk = periodic ? -1 : 0; dk <= (periodic ? 1 : 0); ++dk) {
          const Aabb image = b.translated({di * size.x, 0.0, dk * size.z});
          for (const Aabb& q : slot.log)
            if (image.overlaps(q)) return true;
        }
    }
    return false;
  };

  RunStats stats;
  std::uint32_t above_in_a_row = 0;
  std::uint64_t processed = 0;
  if (options.resume) {
    // Rebuild the settled store and the grid in id order, put the stream back where it stopped
    // (replaying it: each grain's class depends on the masses generated before it), and carry
    // the counters on. The ray index is rebuilt from scratch: it only prunes, never decides.
    const Pack& old = *options.resume;
    std::vector<Vec3> verts(old.vertices_per_grain);
    for (std::size_t g = 0; g < old.grains.size(); ++g) {
      const PackGrain& p = old.grains[g];
      SettledGrain rec;
      rec.stream_index = p.stream_index;
      rec.class_id = p.class_id;
      rec.kind = p.kind;
      rec.fraction = p.fraction;
      rec.sieve_diameter = p.sieve_diameter;
      rec.volume = p.volume;
      rec.area = p.area;
      rec.mass_g = p.mass_g;
      rec.max_diameter = p.max_diameter;
      rec.bounding_radius = p.bounding_radius;
      rec.cg = {p.cg[0], p.cg[1], p.cg[2]};
      rec.orientation = Eigen::Quaterniond(p.orientation[0], p.orientation[1], p.orientation[2], p.orientation[3]);
      rec.steps = p.steps;
      for (std::uint32_t i = 0; i < old.vertices_per_grain; ++i) {
        const auto v = old.vertex(g, i);
        verts[i] = {v[0], v[1], v[2]};
        rec.bounds.grow(verts[i]);
      }
      const std::uint32_t id = store.add(rec, verts);
      grid.insert(id, rec.cg);
    }
    rays.update();
    stats = old.stats;
    stats.stop_reason.clear();
    processed = old.stats.grains_generated;
    above_in_a_row = old.stats.above_in_a_row;
    for (std::uint64_t k = 0; k < processed; ++k) stream.next();
  }
  stats.threads = threads;
  const double elapsed_before = stats.elapsed_s;
  std::vector<Vec3> world;
  auto last_progress = start;
  auto elapsed = [&] { return elapsed_before + std::chrono::duration<double>(Clock::now() - start).count(); };
  // Speculative settling (docs/performance.md): up to `window` grains are in flight. Each round
  // settles the ones that need it in parallel, against the store as it is; then the grains are
  // committed in stream order, each kept only if nothing committed since its snapshot meets the
  // regions it depended on. The first that fails waits for the next round, and with it all after
  // it (order matters). With one thread the window is one grain: plain sequential settling.
  // Either way the pack is the sequential one, bit for bit.
  // The window adapts: it grows while rounds commit everything and shrinks when a conflict
  // stops a round (a wide box of small grains keeps it wide, a narrow one of large grains keeps
  // it small). It only changes how much work is speculative, never the result.
  const std::size_t window_min = threads > 1 ? static_cast<std::size_t>(threads + 1) : 1;
  const std::size_t window_max = threads > 1 ? static_cast<std::size_t>(8 * threads) : 1;
  std::size_t window = threads > 1 ? static_cast<std::size_t>(2 * threads) : 1;
  std::deque<Slot> flight;
  std::vector<Slot*> work;
  bool done = false;

  while (!done && store.size() < scene.max_grains) {
    if (options.stop && options.stop->load(std::memory_order_relaxed)) {
      stats.stop_reason = "interrupted";
      break;
    }
    while (flight.size() < window) flight.emplace_back().spec = stream.next();
    work.clear();
    for (Slot& slot : flight)
      if (slot.dirty) {
        slot.snapshot = store.size();
        work.push_back(&slot);
      }
    if (work.size() == 1) {
      settle(*work[0], *workers.local());
    } else {
      tbb::parallel_for(std::size_t(0), work.size(), [&](std::size_t i) { settle(*work[i], *workers.local()); });
    }
    bool conflict = false;
    while (!flight.empty() && !done && store.size() < scene.max_grains) {
      Slot& slot = flight.front();
      if (conflicts(slot)) {
        slot.dirty = true;
        ++stats.resettled;
        conflict = true;
        break;
      }
      ++processed;
      const GrainSpec& spec = slot.spec;
      FallingGrain& grain = *slot.grain;
      const PathwayResult& path = slot.path;
      stats.translations += path.translations;
      stats.rotations += path.rotations;
      if (path.forced_stop) {
        if (options.trace_grain) std::fprintf(stderr, "grain %llu: forced stop\n", (unsigned long long)spec.index);
        ++stats.forced_stops;
      }
      if (path.outcome == Outcome::removed_sliding) {
        ++stats.removed_sliding;
        flight.pop_front();
        continue;
      }
      if (path.outcome == Outcome::removed_jammed) {
        if (options.trace_grain) std::fprintf(stderr, "grain %llu: jammed, removed\n", (unsigned long long)spec.index);
        ++stats.removed_jammed;
        flight.pop_front();
        continue;
      }
      if (periodic) {
        // Store the grain at the image whose CG lies inside the box (the grid indexes by CG; the
        // other images are found as periodic offsets).
        Vec3 cg = grain.cg();
        cg.x -= size.x * std::floor((cg.x - origin.x) / size.x);
        cg.z -= size.z * std::floor((cg.z - origin.z) / size.z);
        grain.set_cg(cg);
      }
      grain.world_vertices(world);
      SettledGrain rec;
      rec.stream_index = spec.index;
      rec.class_id = spec.class_id;
      rec.kind = spec.kind;
      rec.fraction = spec.fraction;
      rec.sieve_diameter = spec.prototype.sieve_diameter;
      rec.volume = spec.prototype.properties.volume;
      rec.area = spec.prototype.properties.area;
      rec.mass_g = spec.mass_g;
      rec.max_diameter = spec.prototype.properties.max_diameter;
      rec.bounding_radius = spec.prototype.bounding_radius;
      rec.cg = grain.cg();
      rec.orientation = grain.orientation();
      for (const Vec3& v : world) rec.bounds.grow(v);
      rec.steps = path.translations + path.rotations;
      const std::uint32_t id = store.add(rec, world);
      grid.insert(id, rec.cg);
      flight.pop_front();

      // The box is full when full_after grains in a row settle entirely above its top.
      above_in_a_row = rec.bounds.lo.y > box_top ? above_in_a_row + 1 : 0;
      if (above_in_a_row >= scene.full_after) {
        stats.stop_reason = "full";
        done = true;
      }
    }
    // The ray index changes only between rounds (no query runs while it is rebuilt).
    rays.update();
    if (threads > 1) {
      const std::size_t step = static_cast<std::size_t>(threads);
      window = conflict ? std::max(window_min, window > step ? window - step : window_min)
                        : std::min(window_max, window + step);
    }
    if (options.progress && Clock::now() - last_progress > std::chrono::duration<double>(options.progress_interval_s)) {
      last_progress = Clock::now();
      options.progress({store.size(), processed, store.top() - origin.y, elapsed()});
    }
  }
  if (stats.stop_reason.empty()) stats.stop_reason = "max_grains";
  for (const auto& w : workers) {
    const DropStats& ds = w->drop.stats();
    stats.drop_pairs += ds.point_triangle_pairs + ds.triangle_point_pairs + ds.edge_edge_pairs;
    if (const RotationSweep* sweep = w->pathway.sweep()) {
      const SweepStats& ss = sweep->stats();
      stats.sweeps += ss.sweeps;
      stats.sweep_pairs += ss.point_triangle_pairs + ss.triangle_point_pairs + ss.edge_edge_pairs;
      stats.sweep_exact_pairs += ss.exact_pairs;
    }
    if (const ContactFinder* finder = w->pathway.finder()) {
      const ContactSearchStats& cs = finder->stats();
      stats.contact_searches += cs.searches;
      stats.contact_pairs += cs.bounded_pairs;
      stats.contact_exact_pairs += cs.exact_pairs;
    }
  }
  stats.grains_generated = processed;
  stats.above_in_a_row = above_in_a_row;
  stats.elapsed_s = elapsed();
  if (options.progress) options.progress({store.size(), processed, store.top() - origin.y, stats.elapsed_s});
  return make_pack(scene, store, std::move(stats));
}

}  // namespace s3d

// The run loop: scene -> grain stream -> pathway -> settled store (-> Pack for analysis/exports).
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <algorithm>
#include <chrono>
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
    p.sieve_diameter = s.sieve_diameter;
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
  VerticalDrop drop(store, grid, options.use_ray_bound ? &rays : nullptr, origin.y);
  Pathway pathway(scene, store, grid, drop, options.trace_grain);
  GrainStream stream(scene, library);

  RunStats stats;
  stats.threads = threads;
  std::uint32_t above_in_a_row = 0;
  std::vector<Vec3> world;
  auto last_progress = start;
  auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };

  while (store.size() < scene.max_grains) {
    if (options.stop && options.stop->load(std::memory_order_relaxed)) {
      stats.stop_reason = "interrupted";
      break;
    }
    const GrainSpec spec = stream.next();
    FallingGrain grain(spec, library.topology);
    const PathwayResult path = pathway.run(grain);
    stats.translations += path.translations;
    stats.rotations += path.rotations;
    if (path.forced_stop) {
      if (options.trace_grain) std::fprintf(stderr, "grain %llu: forced stop\n", (unsigned long long)spec.index);
      ++stats.forced_stops;
    }
    if (path.outcome == Outcome::removed_sliding) {
      ++stats.removed_sliding;
      continue;
    }
    if (path.outcome == Outcome::removed_jammed) {
      if (options.trace_grain) std::fprintf(stderr, "grain %llu: jammed, removed\n", (unsigned long long)spec.index);
      ++stats.removed_jammed;
      continue;
    }
    if (scene.sides == SidesMode::periodic) {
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
    rays.update();

    // The box is full when full_after grains in a row settle entirely above its top.
    above_in_a_row = rec.bounds.lo.y > box_top ? above_in_a_row + 1 : 0;
    if (above_in_a_row >= scene.full_after) {
      stats.stop_reason = "full";
      break;
    }
    if (options.progress && Clock::now() - last_progress > std::chrono::duration<double>(options.progress_interval_s)) {
      last_progress = Clock::now();
      options.progress({store.size(), stream.generated(), store.top() - origin.y, elapsed()});
    }
  }
  if (stats.stop_reason.empty()) stats.stop_reason = "max_grains";
  const DropStats& ds = drop.stats();
  stats.drop_pairs = ds.point_triangle_pairs + ds.triangle_point_pairs + ds.edge_edge_pairs;
  if (const RotationSweep* sweep = pathway.sweep()) {
    const SweepStats& ss = sweep->stats();
    stats.sweeps = ss.sweeps;
    stats.sweep_pairs = ss.point_triangle_pairs + ss.triangle_point_pairs + ss.edge_edge_pairs;
  }
  stats.grains_generated = stream.generated();
  stats.elapsed_s = elapsed();
  if (options.progress) options.progress({store.size(), stream.generated(), store.top() - origin.y, stats.elapsed_s});
  return make_pack(scene, store, std::move(stats));
}

}  // namespace s3d

// Candidate gathering: the finite-volume grid with per-patch boxes (what the engine uses) against
// Embree's BVH point queries (rtcPointQuery), on a settled pack of the 0.063-0.63 mm tr model
// (~3500 grains, refinement 1).
//
// Two query shapes, as the pathway asks them:
//  - contact search: the settled triangles whose boxes meet a grain's box (every grain of the
//    pack, taken as the grain in motion at rest among its neighbours);
//  - sweep gathering: the settled triangles within one grain diameter of a vertex of the grain
//    (the ball a turn about a contact there can sweep).
// Both methods must return the same triangles (Embree's from a float BVH, so its sphere is padded
// and the exact box test in double decides); counters give triangles per query. Embree's
// callbacks arrive in no particular order, so its list is sorted (grain, triangle) to compare.
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "finite_volume_grid.h"
#include "grain_library.h"
#include "pack_conversion.h"
#include "settle3d/pack_file.h"
#include "settle3d/simulation.h"
#include "settled_store.h"

namespace {

using s3d::Aabb;
using s3d::Vec3;

struct Fixture {
  s3d::Pack pack;
  std::unique_ptr<s3d::GrainLibrary> library;
  std::unique_ptr<s3d::SettledStore> store;
  std::unique_ptr<s3d::FiniteVolumeGrid> grid;
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<std::vector<float>> vertices;
  Vec3 origin;
  std::vector<Aabb> contact_queries;  // boxes
  std::vector<std::pair<Vec3, double>> sweep_queries;  // balls

  Fixture() {
    const s3d::Scene sc = s3d::load_scene(std::string(SETTLE3D_SCENES) + "/quartz_fine_medium_tr.toml");
    pack = s3d::run_scene(sc);
    library = std::make_unique<s3d::GrainLibrary>(pack.scene);
    store = std::make_unique<s3d::SettledStore>(library->topologies, pack.grains.size());
    origin = {sc.box_origin[0], sc.box_origin[1], sc.box_origin[2]};
    const Vec3 size{sc.box_size[0], sc.box_size[1], sc.box_size[2]};
    grid = std::make_unique<s3d::FiniteVolumeGrid>(origin, size, size.y + 4.0 * library->largest_diameter,
                                                   std::max(library->largest_diameter, 1e-3 * std::max(size.x, size.z)),
                                                   false, store->capacity());
    s3d::resume_from(pack, *store, *grid, "the bench pack");
    device = rtcNewDevice("verbose=0");
    scene = rtcNewScene(device);
    for (std::uint32_t g = 0; g < store->size(); ++g) {
      const s3d::Topology& topo = store->topology(g);
      RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
      auto& buf = vertices.emplace_back(std::size_t(topo.vertex_count) * 3 + 1, 0.0f);
      const auto xs = store->xs(g), ys = store->ys(g), zs = store->zs(g);
      for (std::uint32_t i = 0; i < topo.vertex_count; ++i) {
        buf[3 * i + 0] = static_cast<float>(xs[i] - origin.x);
        buf[3 * i + 1] = static_cast<float>(ys[i] - origin.y);
        buf[3 * i + 2] = static_cast<float>(zs[i] - origin.z);
      }
      rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, buf.data(), 0, 3 * sizeof(float),
                                 topo.vertex_count);
      rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, topo.triangles.data(), 0,
                                 sizeof(s3d::Triangle), topo.triangles.size());
      rtcCommitGeometry(geom);
      rtcAttachGeometryByID(scene, geom, g);
      rtcReleaseGeometry(geom);
    }
    rtcCommitScene(scene);
    for (std::uint32_t g = 0; g < store->size(); ++g) {
      const s3d::SettledGrain& rec = store->grain(g);
      contact_queries.push_back(rec.bounds.expanded(1e-9 * rec.sieve_diameter));
      sweep_queries.push_back({store->vertex(g, 0), 2.0 * rec.bounding_radius});
    }
  }
  ~Fixture() {
    rtcReleaseScene(scene);
    rtcReleaseDevice(device);
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

using TriangleRef = std::pair<std::uint32_t, std::uint32_t>;  // grain, local triangle

Aabb triangle_box(const s3d::SettledStore& store, std::uint32_t g, std::uint32_t t) {
  Aabb b;
  for (std::uint32_t k : store.topology(g).triangles[t].v) b.grow(store.vertex(g, k));
  return b;
}

// The engine's way: grid cells, grain boxes, patch boxes, triangle boxes.
void grid_candidates(const Fixture& f, const Aabb& q, std::vector<s3d::CandidateGrain>& grains,
                     std::vector<TriangleRef>& out) {
  out.clear();
  grains.clear();
  f.grid->query(q, *f.store, grains);
  for (const s3d::CandidateGrain& c : grains) {
    const s3d::GrainView gv = f.store->view(c.id);
    const std::uint32_t per = gv.topology->triangles_per_patch;
    const auto triangles = static_cast<std::uint32_t>(gv.mesh().triangles.size());
    for (std::uint32_t p = 0; p < gv.topology->patches; ++p) {
      if (!gv.patch_bounds[p].overlaps(q)) continue;
      for (std::uint32_t t = p * per; t < std::min(triangles, (p + 1) * per); ++t)
        if (triangle_box(*f.store, c.id, t).overlaps(q)) out.push_back({c.id, t});
    }
  }
}

struct QueryData {
  const Fixture* f;
  Aabb box;
  std::vector<TriangleRef>* out;
};

bool collect(RTCPointQueryFunctionArguments* args) {
  auto* d = static_cast<QueryData*>(args->userPtr);
  if (triangle_box(*d->f->store, args->geomID, args->primID).overlaps(d->box)) d->out->push_back({args->geomID, args->primID});
  return false;  // the radius stays: every primitive in it is wanted
}

// Embree: a point query at the box centre with the radius of its half diagonal (padded for the
// float BVH), then the same exact box test.
void embree_candidates(const Fixture& f, const Aabb& q, std::vector<TriangleRef>& out) {
  out.clear();
  const Vec3 c = 0.5 * (q.lo + q.hi);
  const double r = 0.5 * s3d::kern::norm(q.hi - q.lo);
  RTCPointQuery query;
  query.x = static_cast<float>(c.x - f.origin.x);
  query.y = static_cast<float>(c.y - f.origin.y);
  query.z = static_cast<float>(c.z - f.origin.z);
  query.time = 0.0f;
  query.radius = static_cast<float>(r * (1.0 + 1e-5) + 1e-6);
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  QueryData d{&f, q, &out};
  rtcPointQuery(f.scene, &query, &context, collect, &d);
  std::sort(out.begin(), out.end());
}

template <class Queries, class Box>
void check_same(const Fixture& f, const Queries& queries, Box box) {
  std::vector<TriangleRef> a, b;
  std::vector<s3d::CandidateGrain> grains;
  for (const auto& q : queries) {
    grid_candidates(f, box(q), grains, a);
    embree_candidates(f, box(q), b);
    std::sort(a.begin(), a.end());
    if (a != b) {
      std::fprintf(stderr, "grid and Embree disagree: %zu vs %zu triangles\n", a.size(), b.size());
      std::abort();
    }
  }
}

Aabb ball_box(const std::pair<Vec3, double>& b) { return Aabb{b.first, b.first}.expanded(b.second); }
Aabb same_box(const Aabb& b) { return b; }

template <class Queries, class Box>
void run_grid(benchmark::State& state, const Queries& queries, Box box) {
  const Fixture& f = fixture();
  check_same(f, queries, box);
  std::vector<TriangleRef> out;
  std::vector<s3d::CandidateGrain> grains;
  double found = 0;
  for (auto _ : state)
    for (const auto& q : queries) {
      grid_candidates(f, box(q), grains, out);
      found += double(out.size());
    }
  state.counters["s_per_query"] = benchmark::Counter(double(queries.size()), benchmark::Counter::kIsIterationInvariantRate |
                                                                                 benchmark::Counter::kInvert);
  state.counters["triangles_per_query"] = found / double(state.iterations() * queries.size());
}

template <class Queries, class Box>
void run_embree(benchmark::State& state, const Queries& queries, Box box) {
  const Fixture& f = fixture();
  std::vector<TriangleRef> out;
  double found = 0;
  for (auto _ : state)
    for (const auto& q : queries) {
      embree_candidates(f, box(q), out);
      found += double(out.size());
    }
  state.counters["s_per_query"] = benchmark::Counter(double(queries.size()), benchmark::Counter::kIsIterationInvariantRate |
                                                                                 benchmark::Counter::kInvert);
  state.counters["triangles_per_query"] = found / double(state.iterations() * queries.size());
}

void BM_ContactCandidatesGrid(benchmark::State& state) { run_grid(state, fixture().contact_queries, same_box); }
void BM_ContactCandidatesEmbree(benchmark::State& state) { run_embree(state, fixture().contact_queries, same_box); }
void BM_SweepCandidatesGrid(benchmark::State& state) { run_grid(state, fixture().sweep_queries, ball_box); }
void BM_SweepCandidatesEmbree(benchmark::State& state) { run_embree(state, fixture().sweep_queries, ball_box); }
BENCHMARK(BM_ContactCandidatesGrid)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ContactCandidatesEmbree)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SweepCandidatesGrid)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SweepCandidatesEmbree)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::AddCustomContext("build", SETTLE3D_BUILD_INFO);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

// Contact kernels: time per feature pair, scalar reference form against the batched SoA twin.
// Inputs are random grain-sized triangles and segments around the moving feature; the argument
// `spread` (in units of 0.1 mm) sets how far they scatter: 1 gives 7 % point-triangle and 16 %
// edge-edge hits, 10 gives 0.1 % and 0.4 % (most pairs that survive preselection miss).
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "kernels/vertical_edge_edge.h"
#include "kernels/vertical_point_triangle.h"

namespace {

using s3d::kern::Vec3;

struct Soa {
  std::vector<double> c[9];
};

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

Soa random_triangles(std::size_t n, std::uint64_t seed, double spread) {
  std::mt19937_64 rng(seed);
  Soa s;
  for (std::size_t i = 0; i < n; ++i) {
    const double cx = uniform(rng, -0.1, 0.1) * spread, cz = uniform(rng, -0.1, 0.1) * spread;
    for (int k = 0; k < 9; ++k)
      s.c[k].push_back(uniform(rng, -0.1, 0.1) + (k % 3 == 0 ? cx : k % 3 == 2 ? cz : -1.0));
  }
  return s;
}

void BM_PointTriangleScalar(benchmark::State& state) {
  const std::size_t n = 1024;
  const Soa t = random_triangles(1024, 1, double(state.range(0)));
  const Vec3 p{0.01, 0.0, -0.02};
  for (auto _ : state) {
    double best = s3d::kern::kNoShift;
    for (std::size_t i = 0; i < n; ++i) {
      const auto h = s3d::kern::vertical_point_triangle(p, {t.c[0][i], t.c[1][i], t.c[2][i]},
                                                        {t.c[3][i], t.c[4][i], t.c[5][i]},
                                                        {t.c[6][i], t.c[7][i], t.c[8][i]});
      best = std::max(best, h.shift);
    }
    benchmark::DoNotOptimize(best);
  }
  state.counters["ns_per_pair"] =
      benchmark::Counter(double(n), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_PointTriangleBatch(benchmark::State& state) {
  const std::size_t n = 1024;
  const Soa t = random_triangles(1024, 1, double(state.range(0)));
  const s3d::kern::TriangleSoA soa{t.c[0].data(), t.c[1].data(), t.c[2].data(), t.c[3].data(), t.c[4].data(),
                                   t.c[5].data(), t.c[6].data(), t.c[7].data(), t.c[8].data()};
  std::vector<double> out(n);
  const Vec3 p{0.01, 0.0, -0.02};
  for (auto _ : state) {
    s3d::kern::vertical_point_triangle_batch(p, soa, n, out.data());
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["ns_per_pair"] =
      benchmark::Counter(double(n), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_EdgeEdgeScalar(benchmark::State& state) {
  const std::size_t n = 1024;
  const Soa t = random_triangles(1024, 2, double(state.range(0)));
  const Vec3 m0{-0.05, 0.0, 0.01}, m1{0.06, 0.02, -0.01};
  for (auto _ : state) {
    double best = s3d::kern::kNoShift;
    for (std::size_t i = 0; i < n; ++i) {
      const auto h = s3d::kern::vertical_edge_edge(m0, m1, {t.c[0][i], t.c[1][i], t.c[2][i]},
                                                   {t.c[3][i], t.c[4][i], t.c[5][i]});
      best = std::max(best, h.shift);
    }
    benchmark::DoNotOptimize(best);
  }
  state.counters["ns_per_pair"] =
      benchmark::Counter(double(n), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_EdgeEdgeBatch(benchmark::State& state) {
  const std::size_t n = 1024;
  const Soa t = random_triangles(1024, 2, double(state.range(0)));
  const s3d::kern::SegmentSoA soa{t.c[0].data(), t.c[1].data(), t.c[2].data(),
                                  t.c[3].data(), t.c[4].data(), t.c[5].data()};
  std::vector<double> out(n);
  const Vec3 m0{-0.05, 0.0, 0.01}, m1{0.06, 0.02, -0.01};
  for (auto _ : state) {
    s3d::kern::vertical_edge_edge_batch(m0, m1, soa, n, out.data());
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["ns_per_pair"] =
      benchmark::Counter(double(n), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

BENCHMARK(BM_PointTriangleScalar)->Arg(1)->Arg(10);
BENCHMARK(BM_PointTriangleBatch)->Arg(1)->Arg(10);
BENCHMARK(BM_EdgeEdgeScalar)->Arg(1)->Arg(10);
BENCHMARK(BM_EdgeEdgeBatch)->Arg(1)->Arg(10);

}  // namespace

BENCHMARK_MAIN();

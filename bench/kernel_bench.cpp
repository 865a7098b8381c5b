// Contact kernels: time per feature pair, the scalar reference form against its batched twin, for
// the vertical kernels (A.1-A.21) and the rotation kernels (A.3-A.4, re-derived). Each kernel has
// BM_<Kernel>Scalar and BM_<Kernel>Batch over the same 1024 pairs, first in a dense-hit case (the
// pairs are built around actual contacts), then in a sparse-hit case (scattered as preselection
// leaves them, most miss); the ns_per_pair and hit_fraction counters, and at the end a table of
// batch / scalar ratios per kernel and case. The batched kernels run with the widest instruction
// set this CPU has (BM_*BatchAvx2 also with AVX2, BM_*BatchSse2 with the baseline one). Last, the falling grain's face
// normals (one per triangle after each turn), the scalar loop against the batched one.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "kernels/rotation_batch.h"
#include "kernels/rotation_contact.h"
#include "kernels/simd_isa.h"
#include "kernels/triangle_normals.h"
#include "kernels/vertical_edge_edge.h"
#include "kernels/vertical_point_triangle.h"

namespace {

using s3d::kern::Vec3;
constexpr std::size_t kPairs = 1024;
enum Case : int { kDense = 0, kSparse = 1 };
const char* case_name(int c) { return c == kDense ? "dense" : "sparse"; }

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

// Columns of lanes: vertical kernels use corners/segments (9 or 6 columns), rotation kernels a
// point or segment per lane besides (12 or 15).
struct Columns {
  std::vector<double> c[15];
  void push(std::initializer_list<Vec3> points) {
    int k = 0;
    for (const Vec3& v : points) {
      c[k++].push_back(v.x);
      c[k++].push_back(v.y);
      c[k++].push_back(v.z);
    }
  }
  Vec3 at(int k, std::size_t i) const { return {c[k][i], c[k + 1][i], c[k + 2][i]}; }
};

void counters(benchmark::State& state, double hits) {
  state.counters["ns_per_pair"] =
      benchmark::Counter(double(kPairs), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["hit_fraction"] = hits / double(kPairs);
}

// --- Vertical translation ------------------------------------------------------------------
// Triangles around a falling point: dense, their projections cover its (x, z); sparse, spread
// ten times wider.
Columns vertical_triangles(int c) {
  std::mt19937_64 rng(1);
  const double spread = c == kDense ? 1.0 : 10.0;
  Columns t;
  for (std::size_t i = 0; i < kPairs; ++i) {
    const double cx = uniform(rng, -0.1, 0.1) * spread, cz = uniform(rng, -0.1, 0.1) * spread;
    Vec3 v[3];
    for (Vec3& p : v) p = {cx + uniform(rng, -0.1, 0.1), -1.0 + uniform(rng, -0.1, 0.1), cz + uniform(rng, -0.1, 0.1)};
    t.push({v[0], v[1], v[2]});
  }
  return t;
}

const Vec3 kFallingPoint{0.01, 0.0, -0.02};
const Vec3 kFallingEdge[2] = {{-0.05, 0.0, 0.01}, {0.06, 0.02, -0.01}};

void BM_VerticalPointTriangleScalar(benchmark::State& state) {
  const Columns t = vertical_triangles(int(state.range(0)));
  double hits = 0;
  for (std::size_t i = 0; i < kPairs; ++i)
    hits += s3d::kern::vertical_point_triangle(kFallingPoint, t.at(0, i), t.at(3, i), t.at(6, i)).shift != s3d::kern::kNoShift;
  for (auto _ : state) {
    double best = s3d::kern::kNoShift;
    for (std::size_t i = 0; i < kPairs; ++i)
      best = std::max(best, s3d::kern::vertical_point_triangle(kFallingPoint, t.at(0, i), t.at(3, i), t.at(6, i)).shift);
    benchmark::DoNotOptimize(best);
  }
  counters(state, hits);
  state.SetLabel(case_name(int(state.range(0))));
}

void vertical_point_triangle_batch(benchmark::State& state, s3d::kern::Isa isa) {
  if (!s3d::kern::cpu_has(isa)) return state.SkipWithError("this CPU does not run this instruction set");
  const Columns t = vertical_triangles(int(state.range(0)));
  const s3d::kern::TriangleSoA soa{t.c[0].data(), t.c[1].data(), t.c[2].data(), t.c[3].data(), t.c[4].data(),
                                   t.c[5].data(), t.c[6].data(), t.c[7].data(), t.c[8].data()};
  std::vector<double> out(kPairs);
  double hits = 0;
  s3d::kern::vertical_point_triangle_batch(kFallingPoint, soa, kPairs, out.data(), isa);
  for (double v : out) hits += v != s3d::kern::kNoShift;
  for (auto _ : state) {
    s3d::kern::vertical_point_triangle_batch(kFallingPoint, soa, kPairs, out.data(), isa);
    benchmark::DoNotOptimize(out.data());
  }
  counters(state, hits);
  state.SetLabel(case_name(int(state.range(0))));
}
void BM_VerticalPointTriangleBatch(benchmark::State& state) { vertical_point_triangle_batch(state, s3d::kern::best_isa()); }
void BM_VerticalPointTriangleBatchSse2(benchmark::State& state) { vertical_point_triangle_batch(state, s3d::kern::Isa::baseline); }
void BM_VerticalPointTriangleBatchAvx2(benchmark::State& state) { vertical_point_triangle_batch(state, s3d::kern::Isa::avx2); }

void BM_VerticalEdgeEdgeScalar(benchmark::State& state) {
  const Columns t = vertical_triangles(int(state.range(0)));
  double hits = 0;
  for (std::size_t i = 0; i < kPairs; ++i)
    hits += s3d::kern::vertical_edge_edge(kFallingEdge[0], kFallingEdge[1], t.at(0, i), t.at(3, i)).shift != s3d::kern::kNoShift;
  for (auto _ : state) {
    double best = s3d::kern::kNoShift;
    for (std::size_t i = 0; i < kPairs; ++i)
      best = std::max(best, s3d::kern::vertical_edge_edge(kFallingEdge[0], kFallingEdge[1], t.at(0, i), t.at(3, i)).shift);
    benchmark::DoNotOptimize(best);
  }
  counters(state, hits);
  state.SetLabel(case_name(int(state.range(0))));
}

void vertical_edge_edge_batch(benchmark::State& state, s3d::kern::Isa isa) {
  if (!s3d::kern::cpu_has(isa)) return state.SkipWithError("this CPU does not run this instruction set");
  const Columns t = vertical_triangles(int(state.range(0)));
  const s3d::kern::SegmentSoA soa{t.c[0].data(), t.c[1].data(), t.c[2].data(), t.c[3].data(), t.c[4].data(), t.c[5].data()};
  std::vector<double> out(kPairs);
  double hits = 0;
  s3d::kern::vertical_edge_edge_batch(kFallingEdge[0], kFallingEdge[1], soa, kPairs, out.data(), isa);
  for (double v : out) hits += v != s3d::kern::kNoShift;
  for (auto _ : state) {
    s3d::kern::vertical_edge_edge_batch(kFallingEdge[0], kFallingEdge[1], soa, kPairs, out.data(), isa);
    benchmark::DoNotOptimize(out.data());
  }
  counters(state, hits);
  state.SetLabel(case_name(int(state.range(0))));
}
void BM_VerticalEdgeEdgeBatch(benchmark::State& state) { vertical_edge_edge_batch(state, s3d::kern::best_isa()); }
void BM_VerticalEdgeEdgeBatchSse2(benchmark::State& state) { vertical_edge_edge_batch(state, s3d::kern::Isa::baseline); }
void BM_VerticalEdgeEdgeBatchAvx2(benchmark::State& state) { vertical_edge_edge_batch(state, s3d::kern::Isa::avx2); }

// --- Rotation about z ----------------------------------------------------------------------
// Frame of eq. 7/8: the moving features turn about z (sense +1) by up to kMaxAngle. Dense: each
// fixed feature is placed across the path of the moving one at an angle within the turn (most
// pairs meet); sparse: 2 % of the lanes are built that way, the others near the moving feature's
// path as the sweep's preselection hands them over (same axial range, comparable distance from
// the axis, on or near the arc of the turn): few meet within the turn.
constexpr double kMaxAngle = 0.5;
constexpr double kSparseAcross = 0.02;

Vec3 turned(Vec3 p, double a) { return {std::cos(a) * p.x - std::sin(a) * p.y, std::sin(a) * p.x + std::cos(a) * p.y, p.z}; }

Columns rotation_point_lanes(int c) {
  std::mt19937_64 rng(2);
  Columns t;
  for (std::size_t i = 0; i < kPairs; ++i) {
    const double rho = uniform(rng, 0.2, 1.0), phi = uniform(rng, -std::numbers::pi, std::numbers::pi);
    const Vec3 p{rho * std::cos(phi), rho * std::sin(phi), uniform(rng, -0.5, 0.5)};
    const bool across = c == kDense || uniform(rng, 0.0, 1.0) < kSparseAcross;
    // Sparse: as the sweep's preselection passes them, near the point's path (its axial range,
    // within the face's reach of its radius, on the arc it turns through) but mostly missing.
    const Vec3 centre = across ? turned(p, uniform(rng, 0.0, kMaxAngle))
                               : turned(p, uniform(rng, -0.3, kMaxAngle + 0.3)) +
                                     Vec3{uniform(rng, -0.2, 0.2), uniform(rng, -0.2, 0.2), uniform(rng, -0.15, 0.15)};
    Vec3 v[3];
    for (Vec3& q : v) q = {centre.x + uniform(rng, -0.15, 0.15), centre.y + uniform(rng, -0.15, 0.15), centre.z + uniform(rng, -0.15, 0.15)};
    // Outward normal against the velocity there (so a crossing is an approach) in the dense case.
    const Vec3 vel{-centre.y, centre.x, 0.0};
    const Vec3 n = s3d::kern::cross(v[1] - v[0], v[2] - v[0]);
    if (across && s3d::kern::dot(n, vel) > 0.0) std::swap(v[1], v[2]);
    t.push({p, v[0], v[1], v[2]});
  }
  return t;
}

Columns rotation_edge_lanes(int c) {
  std::mt19937_64 rng(3);
  Columns t;
  for (std::size_t i = 0; i < kPairs; ++i) {
    const double rho = uniform(rng, 0.2, 1.0), phi = uniform(rng, -std::numbers::pi, std::numbers::pi);
    const Vec3 m0{rho * std::cos(phi), rho * std::sin(phi), uniform(rng, -0.5, 0.5)};
    const Vec3 m1 = m0 + Vec3{uniform(rng, -0.2, 0.2), uniform(rng, -0.2, 0.2), uniform(rng, -0.2, 0.2)};
    Vec3 n0, n1;
    if (c == kDense || uniform(rng, 0.0, 1.0) < kSparseAcross) {
      const Vec3 hit = turned(m0 + uniform(rng, 0.0, 1.0) * (m1 - m0), uniform(rng, 0.0, kMaxAngle));
      const Vec3 d{uniform(rng, -0.2, 0.2), uniform(rng, -0.2, 0.2), uniform(rng, -0.2, 0.2)};
      const double t0 = uniform(rng, 0.0, 1.0);
      n0 = hit - t0 * d;
      n1 = n0 + d;
    } else {
      // As the sweep's preselection passes them: sharing the moving edge's axial range, at a
      // distance from the axis within its radial range, and on the arc it turns through.
      const Vec3 near = turned(m0 + uniform(rng, 0.0, 1.0) * (m1 - m0), uniform(rng, -0.3, kMaxAngle + 0.3));
      n0 = near + Vec3{uniform(rng, -0.15, 0.15), uniform(rng, -0.15, 0.15), uniform(rng, -0.1, 0.1)};
      n1 = n0 + Vec3{uniform(rng, -0.2, 0.2), uniform(rng, -0.2, 0.2), uniform(rng, -0.2, 0.2)};
    }
    // The fixed solid's outward direction, at random: an approach or not.
    const Vec3 bn{uniform(rng, -1.0, 1.0), uniform(rng, -1.0, 1.0), uniform(rng, -1.0, 1.0)};
    t.push({m0, m1, n0, n1, bn});
  }
  return t;
}

s3d::kern::PointTriangleLanes point_lanes(const Columns& t) {
  return {t.c[0].data(), t.c[1].data(), t.c[2].data(), t.c[3].data(), t.c[4].data(),  t.c[5].data(),
          t.c[6].data(), t.c[7].data(), t.c[8].data(), t.c[9].data(), t.c[10].data(), t.c[11].data()};
}
s3d::kern::EdgeEdgeLanes edge_lanes(const Columns& t) {
  return {t.c[0].data(), t.c[1].data(), t.c[2].data(),  t.c[3].data(),  t.c[4].data(),
          t.c[5].data(), t.c[6].data(), t.c[7].data(),  t.c[8].data(),  t.c[9].data(),
          t.c[10].data(), t.c[11].data(), t.c[12].data(), t.c[13].data(), t.c[14].data()};
}

void BM_RotationPointTriangleScalar(benchmark::State& state) {
  const Columns t = rotation_point_lanes(int(state.range(0)));
  double hits = 0;
  for (std::size_t i = 0; i < kPairs; ++i)
    hits += s3d::kern::rotation_point_triangle(t.at(0, i), t.at(3, i), t.at(6, i), t.at(9, i), 1.0, kMaxAngle).angle !=
            s3d::kern::kNoAngle;
  for (auto _ : state) {
    double first = s3d::kern::kNoAngle;
    for (std::size_t i = 0; i < kPairs; ++i)
      first = std::min(first, s3d::kern::rotation_point_triangle(t.at(0, i), t.at(3, i), t.at(6, i), t.at(9, i), 1.0, kMaxAngle).angle);
    benchmark::DoNotOptimize(first);
  }
  counters(state, hits);
  state.SetLabel(case_name(int(state.range(0))));
}

void rotation_point_triangle_batch(benchmark::State& state, s3d::kern::Isa isa) {
  if (!s3d::kern::cpu_has(isa)) return state.SkipWithError("this CPU does not run this instruction set");
  const Columns t = rotation_point_lanes(int(state.range(0)));
  std::vector<double> angle(kPairs), keep(kPairs);
  s3d::kern::rotation_point_triangle_batch(point_lanes(t), kPairs, 1.0, kMaxAngle, angle.data(), keep.data(), isa);
  double hits = 0, kept = 0;
  for (std::size_t i = 0; i < kPairs; ++i) {
    hits += angle[i] != s3d::kern::kNoAngle;
    kept += keep[i];
  }
  for (auto _ : state) {
    s3d::kern::rotation_point_triangle_batch(point_lanes(t), kPairs, 1.0, kMaxAngle, angle.data(), keep.data(), isa);
    benchmark::DoNotOptimize(angle.data());
  }
  counters(state, hits);
  state.counters["exact_fraction"] = kept / double(kPairs);  // lanes the filter passed on
  state.SetLabel(case_name(int(state.range(0))));
}
void BM_RotationPointTriangleBatch(benchmark::State& state) { rotation_point_triangle_batch(state, s3d::kern::best_isa()); }
void BM_RotationPointTriangleBatchSse2(benchmark::State& state) { rotation_point_triangle_batch(state, s3d::kern::Isa::baseline); }
void BM_RotationPointTriangleBatchAvx2(benchmark::State& state) { rotation_point_triangle_batch(state, s3d::kern::Isa::avx2); }

void BM_RotationEdgeEdgeScalar(benchmark::State& state) {
  const Columns t = rotation_edge_lanes(int(state.range(0)));
  double hits = 0;
  for (std::size_t i = 0; i < kPairs; ++i)
    hits += s3d::kern::rotation_edge_edge(t.at(0, i), t.at(3, i), t.at(6, i), t.at(9, i), t.at(12, i), 1.0, kMaxAngle).angle !=
            s3d::kern::kNoAngle;
  for (auto _ : state) {
    double first = s3d::kern::kNoAngle;
    for (std::size_t i = 0; i < kPairs; ++i)
      first = std::min(first, s3d::kern::rotation_edge_edge(t.at(0, i), t.at(3, i), t.at(6, i), t.at(9, i), t.at(12, i), 1.0,
                                                            kMaxAngle).angle);
    benchmark::DoNotOptimize(first);
  }
  counters(state, hits);
  state.SetLabel(case_name(int(state.range(0))));
}

void rotation_edge_edge_batch(benchmark::State& state, s3d::kern::Isa isa) {
  if (!s3d::kern::cpu_has(isa)) return state.SkipWithError("this CPU does not run this instruction set");
  const Columns t = rotation_edge_lanes(int(state.range(0)));
  std::vector<double> angle(kPairs), keep(kPairs);
  s3d::kern::rotation_edge_edge_batch(edge_lanes(t), kPairs, 1.0, kMaxAngle, angle.data(), keep.data(), isa);
  double hits = 0, kept = 0;
  for (std::size_t i = 0; i < kPairs; ++i) {
    hits += angle[i] != s3d::kern::kNoAngle;
    kept += keep[i];
  }
  for (auto _ : state) {
    s3d::kern::rotation_edge_edge_batch(edge_lanes(t), kPairs, 1.0, kMaxAngle, angle.data(), keep.data(), isa);
    benchmark::DoNotOptimize(angle.data());
  }
  counters(state, hits);
  state.counters["exact_fraction"] = kept / double(kPairs);
  state.SetLabel(case_name(int(state.range(0))));
}
void BM_RotationEdgeEdgeBatch(benchmark::State& state) { rotation_edge_edge_batch(state, s3d::kern::best_isa()); }
void BM_RotationEdgeEdgeBatchSse2(benchmark::State& state) { rotation_edge_edge_batch(state, s3d::kern::Isa::baseline); }
void BM_RotationEdgeEdgeBatchAvx2(benchmark::State& state) { rotation_edge_edge_batch(state, s3d::kern::Isa::avx2); }

// --- The falling grain's normals (kernels/triangle_normals.h) ------------------------------
// One per triangle after every turn; a "pair" here is a triangle. No hits to be dense or sparse:
// both cases are the same 1024 triangles over 600 points.
struct NormalsInput {
  std::vector<Vec3> points;
  std::vector<std::uint32_t> corners;
};
NormalsInput normals_input() {
  std::mt19937_64 rng(7);
  NormalsInput in;
  for (int i = 0; i < 600; ++i) in.points.push_back({uniform(rng, -0.3, 0.3), uniform(rng, -0.3, 0.3), uniform(rng, -0.3, 0.3)});
  for (std::size_t t = 0; t < 3 * kPairs; ++t) in.corners.push_back(static_cast<std::uint32_t>(rng() % in.points.size()));
  return in;
}

void BM_TriangleNormalsScalar(benchmark::State& state) {
  const NormalsInput in = normals_input();
  std::vector<Vec3> normals(kPairs);
  for (auto _ : state) {
    for (std::size_t t = 0; t < kPairs; ++t) {
      const Vec3 a = in.points[in.corners[3 * t]], b = in.points[in.corners[3 * t + 1]], c = in.points[in.corners[3 * t + 2]];
      normals[t] = s3d::kern::normalized(s3d::kern::cross(b - a, c - a));
    }
    benchmark::DoNotOptimize(normals.data());
    benchmark::ClobberMemory();
  }
  counters(state, double(kPairs));
}

void triangle_normals_batch(benchmark::State& state, s3d::kern::Isa isa) {
  if (!s3d::kern::cpu_has(isa)) return state.SkipWithError("this CPU does not run this instruction set");
  const NormalsInput in = normals_input();
  std::vector<Vec3> normals(kPairs);
  std::vector<double> scratch(3 * kPairs);
  for (auto _ : state) {
    s3d::kern::triangle_normals(in.points.data(), in.corners.data(), kPairs, scratch.data(), scratch.data() + kPairs,
                                scratch.data() + 2 * kPairs, normals.data(), isa);
    benchmark::DoNotOptimize(normals.data());
    benchmark::ClobberMemory();
  }
  counters(state, double(kPairs));
}
void BM_TriangleNormalsBatch(benchmark::State& state) { triangle_normals_batch(state, s3d::kern::best_isa()); }
void BM_TriangleNormalsBatchSse2(benchmark::State& state) { triangle_normals_batch(state, s3d::kern::Isa::baseline); }
void BM_TriangleNormalsBatchAvx2(benchmark::State& state) { triangle_normals_batch(state, s3d::kern::Isa::avx2); }

// Dense first, the sparse case last.
#define S3D_KERNEL_BENCH(name) BENCHMARK(name)->Arg(kDense)->Arg(kSparse)
S3D_KERNEL_BENCH(BM_VerticalPointTriangleScalar);
S3D_KERNEL_BENCH(BM_VerticalPointTriangleBatch);
S3D_KERNEL_BENCH(BM_VerticalPointTriangleBatchSse2);
S3D_KERNEL_BENCH(BM_VerticalPointTriangleBatchAvx2);
S3D_KERNEL_BENCH(BM_VerticalEdgeEdgeScalar);
S3D_KERNEL_BENCH(BM_VerticalEdgeEdgeBatch);
S3D_KERNEL_BENCH(BM_VerticalEdgeEdgeBatchSse2);
S3D_KERNEL_BENCH(BM_VerticalEdgeEdgeBatchAvx2);
S3D_KERNEL_BENCH(BM_RotationPointTriangleScalar);
S3D_KERNEL_BENCH(BM_RotationPointTriangleBatch);
S3D_KERNEL_BENCH(BM_RotationPointTriangleBatchSse2);
S3D_KERNEL_BENCH(BM_RotationPointTriangleBatchAvx2);
S3D_KERNEL_BENCH(BM_RotationEdgeEdgeScalar);
S3D_KERNEL_BENCH(BM_RotationEdgeEdgeBatch);
S3D_KERNEL_BENCH(BM_RotationEdgeEdgeBatchSse2);
S3D_KERNEL_BENCH(BM_RotationEdgeEdgeBatchAvx2);
S3D_KERNEL_BENCH(BM_TriangleNormalsScalar);
S3D_KERNEL_BENCH(BM_TriangleNormalsBatch);
S3D_KERNEL_BENCH(BM_TriangleNormalsBatchSse2);
S3D_KERNEL_BENCH(BM_TriangleNormalsBatchAvx2);

// Console output as usual, then scalar / batch per kernel and case (from the median when
// repetitions are asked for, else the single run).
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      if (r.run_type == Run::RT_Aggregate && r.aggregate_name != "median") continue;
      const std::string name = r.run_name.function_name;  // BM_<Kernel><Variant>
      const int arg = r.run_name.args.back() == '0' ? kDense : kSparse;
      const auto it = r.counters.find("ns_per_pair");
      if (it == r.counters.end()) continue;
      ns_[name][arg] = 1e9 * it->second.value;  // the counter is in seconds per pair
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    std::printf("\nscalar / batch (ns per pair), higher is better for the batch (batch: %s):\n",
                s3d::kern::isa_name(s3d::kern::best_isa()));
    std::printf("%-24s %-7s %8s %8s %8s %8s %8s %8s %8s\n", "kernel", "case", "scalar", "batch", "avx2", "sse2",
                "ratio", "avx2", "sse2");
    for (const char* k : {"VerticalPointTriangle", "VerticalEdgeEdge", "RotationPointTriangle", "RotationEdgeEdge",
                          "TriangleNormals"})
      for (int c : {kDense, kSparse}) {
        const std::string base = std::string("BM_") + k;
        const double s = ns_[base + "Scalar"][c], b = ns_[base + "Batch"][c], b2 = ns_[base + "BatchSse2"][c],
                     b3 = ns_[base + "BatchAvx2"][c];
        auto ratio = [s](double t) { return t > 0 ? s / t : 0.0; };
        if (s > 0 && b > 0)
          std::printf("%-24s %-7s %8.2f %8.2f %8.2f %8.2f %7.2fx %7.2fx %7.2fx\n", k, case_name(c), s, b, b3, b2,
                      ratio(b), ratio(b3), ratio(b2));
      }
  }

 private:
  std::map<std::string, std::map<int, double>> ns_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::AddCustomContext("isa", s3d::kern::isa_name(s3d::kern::best_isa()));
#ifdef SETTLE3D_BUILD_INFO
  benchmark::AddCustomContext("build", SETTLE3D_BUILD_INFO);
#endif
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}

// The sweep's axial index (axial_index.h): visit() must call back exactly the items whose axial
// range, radial range and arc pass the three tests against the query, each once. Why: the sweep
// pairs a settled feature only with the leading features the index returns, so an item missed is
// a contact the turning grain passes through, and an item returned twice is a pair tested twice.
// Checked against a scan of every item with the same three tests, on random items (thin and long,
// full and partial arcs, arcs across the 0 / 2 pi seam) and random queries, for index sizes
// around the scan's block of 8 (the arrays are padded to whole blocks) and on every instruction
// set the CPU runs.
#include <gtest/gtest.h>

#include <algorithm>
#include <numbers>
#include <random>
#include <vector>

#include "axial_index.h"

namespace s3d {
namespace {

struct Item {
  double zlo, zhi, rlo, rhi;
  AngularArc arc;
};

double uniform(std::mt19937_64& rng, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }

AngularArc random_arc(std::mt19937_64& rng) {
  if (uniform(rng, 0.0, 1.0) < 0.15) return {};  // full
  return {uniform(rng, -2.0 * std::numbers::pi, 2.0 * std::numbers::pi), uniform(rng, 0.0, 2.5), false};
}

// The three tests as the index states them, written out for one item.
bool passes(const Item& it, const FeatureExtent& q, double tol, double turn) {
  const double a = q.zlo - tol, b = q.zhi + tol;
  if (!(it.zlo <= b && it.zhi >= a)) return false;
  if (!(it.rlo <= q.rhi + tol && it.rhi >= q.rlo - tol)) return false;
  if (q.arc.full || it.arc.full) return true;
  // The moving arc [lo, lo + span + turn] meets the settled [qlo, qlo + qspan] (both wrapped).
  const double two_pi = 2.0 * std::numbers::pi;
  auto wrap = [&](double x) {
    while (x < 0.0) x += two_pi;
    while (x >= two_pi) x -= two_pi;
    return x;
  };
  const double mlo = wrap(it.arc.lo), qlo = wrap(q.arc.lo);
  double ahead = qlo - mlo, behind = mlo - qlo;
  if (ahead < 0.0) ahead += two_pi;
  if (behind < 0.0) behind += two_pi;
  return ahead <= it.arc.span + turn || behind <= q.arc.span;
}

void check(kern::Isa isa, std::size_t count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<Item> items(count);
  AxialIndex index;
  index.set_isa(isa);
  index.clear();
  for (std::uint32_t i = 0; i < count; ++i) {
    Item& it = items[i];
    const double z = uniform(rng, -1.0, 1.0), len = uniform(rng, 0.0, 1.0) < 0.1 ? uniform(rng, 0.5, 1.5) : uniform(rng, 0.0, 0.2);
    const double r = uniform(rng, 0.0, 1.0);
    it = {z, z + len, r, r + uniform(rng, 0.0, 0.3), random_arc(rng)};
    index.add(i, it.zlo, it.zhi, it.rlo, it.rhi, it.arc);
  }
  index.build();
  ASSERT_EQ(index.size(), count);
  std::vector<std::uint32_t> got;
  for (int k = 0; k < 300; ++k) {
    const double z = uniform(rng, -1.3, 1.3), r = uniform(rng, 0.0, 1.2);
    const FeatureExtent q{z, z + uniform(rng, 0.0, 0.3), r, r + uniform(rng, 0.0, 0.2), random_arc(rng)};
    const double tol = uniform(rng, 0.0, 1.0) < 0.5 ? 0.0 : 1e-3, turn = uniform(rng, 0.0, 1.0);
    got.clear();
    index.visit(q, tol, turn, [&](std::uint32_t i) { got.push_back(i); });
    std::sort(got.begin(), got.end());
    std::vector<std::uint32_t> want;
    for (std::uint32_t i = 0; i < count; ++i)
      if (passes(items[i], q, tol, turn)) want.push_back(i);
    ASSERT_EQ(got, want) << "items " << count << ", query " << k << ", seed " << seed;
  }
}

TEST(AxialIndex, VisitsExactlyTheItemsThatPassOnEveryIsa) {
  for (const kern::Isa isa : kern::kAllIsas) {
    if (!kern::cpu_has(isa)) continue;
    SCOPED_TRACE(kern::isa_name(isa));
    for (const std::size_t count : {1u, 2u, 7u, 8u, 9u, 15u, 16u, 17u, 63u, 200u, 1000u})
      check(isa, count, 100 + count);
  }
}

TEST(AxialIndex, ReusedForSmallerIndicesKeepsNoStaleItems) {
  // The sweep rebuilds the same index for every turn, often with fewer items than before: the
  // padding past the new last item must hide the old ones.
  AxialIndex index;
  for (std::uint32_t i = 0; i < 40; ++i) index.add(i, 0.0, 1.0, 0.0, 1.0, AngularArc{});
  index.build();
  index.clear();
  for (std::uint32_t i = 0; i < 3; ++i) index.add(i, 0.0, 1.0, 0.0, 1.0, AngularArc{});
  index.build();
  std::vector<std::uint32_t> got;
  index.visit({0.0, 1.0, 0.0, 1.0, AngularArc{}}, 0.0, 0.0, [&](std::uint32_t i) { got.push_back(i); });
  EXPECT_EQ(got, (std::vector<std::uint32_t>{0, 1, 2}));
}

}  // namespace
}  // namespace s3d

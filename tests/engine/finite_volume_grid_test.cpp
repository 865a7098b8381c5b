// The finite-volume grid with size levels (finite_volume_grid.h): a query must return exactly the
// grains whose boxes meet the query box, whatever level each grain went into. Why: the contact
// finder, the sweep and the drop see only what the grid returns, so a grain missed at a level's
// edge would be passed through by the grain in motion. Checked against a scan of every grain, on
// grains from 0.01 to 0.35 mm across (four levels), in walled and periodic boxes, with queries of
// every size, near the sides, above the grid and at a snapshot limit; and a pathway's view of it
// (grid_view.h), which answers boxes inside one it searched from that answer.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "finite_volume_grid.h"
#include "grid_view.h"
#include "icosphere.h"
#include "kernels/periodic_images.h"
#include "settled_store.h"

namespace s3d {
namespace {

void check_grid(bool periodic) {
  const Icosphere ico = make_icosphere(1);
  const std::vector<Topology> topologies = {ico.topology};
  const Vec3 origin{0.0, 0.0, 0.0}, size{3.0, 3.0, 3.0};
  const std::uint32_t n = 6000;
  SettledStore store(topologies, n);
  const double largest = 0.7, smallest = 0.02;
  FiniteVolumeGrid grid(origin, size, size.y + 4.0 * largest, largest, periodic, store.capacity(), smallest);
  ASSERT_EQ(grid.levels(), 3u);  // cells 0.7, 0.175, 0.04375 mm
  std::mt19937_64 rng(periodic ? 5 : 3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::uint32_t g = 0; g < n; ++g) {
    // Radii spread over the levels, most of them small (as in a silt pack); a few CGs above the
    // grid and, with walls, outside the sides, which clamp into the edge cells.
    const double r = g % 50 == 0 ? 0.35 : g % 7 == 0 ? 0.08 : 0.01 + 0.02 * u(rng);
    // (Periodic runs keep every CG inside the box's x and z.)
    const double lo = periodic ? 0.0 : -0.2, span = periodic ? 3.0 : 3.4;
    const Vec3 cg{lo + span * u(rng), 6.0 * u(rng) * u(rng) + (g % 97 == 0 ? 8.0 : 0.0), lo + span * u(rng)};
    std::vector<Vec3> v = ico.vertices;
    for (Vec3& p : v) p = cg + r * p;
    SettledGrain rec;
    rec.cg = cg;
    rec.bounding_radius = r;
    for (const Vec3& p : v) rec.bounds.grow(p);
    ASSERT_EQ(store.add(rec, 0, v), g);
    grid.insert(g, cg, r);
  }
  const kern::PeriodicImages images = kern::periodic_images(size.x, size.z, periodic);
  std::vector<CandidateGrain> found, expected;
  for (int q = 0; q < 3000; ++q) {
    const double half = q % 3 == 0 ? 0.005 : q % 3 == 1 ? 0.05 : 0.4;
    const Vec3 c{-0.3 + 3.6 * u(rng), -0.2 + 9.0 * u(rng), -0.3 + 3.6 * u(rng)};
    const Aabb box{c - Vec3{half, half, half}, c + Vec3{half, half, half}};
    const std::uint32_t limit = q % 5 == 0 ? std::uint32_t(u(rng) * n) : kAllGrains;
    found.clear();
    grid.query(box, store, found, limit);
    expected.clear();
    for (std::uint32_t g = 0; g < std::min(n, limit); ++g)
      for (int k = 0; k < images.count; ++k)
        if (store.grain(g).bounds.translated(images.shift[k]).overlaps(box)) expected.push_back({g, images.shift[k]});
    std::sort(expected.begin(), expected.end(), [](const CandidateGrain& a, const CandidateGrain& b) {
      if (a.id != b.id) return a.id < b.id;
      if (a.offset.x != b.offset.x) return a.offset.x < b.offset.x;
      return a.offset.z < b.offset.z;
    });
    ASSERT_EQ(found.size(), expected.size()) << "query " << q;
    for (std::size_t i = 0; i < found.size(); ++i) {
      ASSERT_EQ(found[i].id, expected[i].id) << "query " << q;
      ASSERT_EQ(found[i].offset.x, expected[i].offset.x) << "query " << q;
      ASSERT_EQ(found[i].offset.z, expected[i].offset.z) << "query " << q;
    }
  }

  // A pathway's view answers a box inside one it searched before from that answer: the same
  // grains in the same order as the grid's own query, and nothing from before a new snapshot.
  GridView view(grid, store);
  for (int q = 0; q < 600; ++q) {
    const std::uint32_t snapshot = q % 4 == 0 ? std::uint32_t(u(rng) * n) : kAllGrains;
    view.begin(snapshot, nullptr);
    const double half = q % 2 == 0 ? 0.1 : 0.5;
    const Vec3 c{-0.3 + 3.6 * u(rng), -0.2 + 7.0 * u(rng), -0.3 + 3.6 * u(rng)};
    const Aabb outer{c - Vec3{half, half, half}, c + Vec3{half, half, half}};
    for (int k = 0; k < 6; ++k) {
      // Boxes inside the first (the answer filtered), straddling it, or the first again.
      Aabb inner = outer;
      if (k > 0) {
        const double h = half * (0.05 + 0.6 * u(rng));
        const double reach = k == 5 ? 1.5 : 1.0;  // the last one pokes out of the outer box
        const Vec3 d{(2.0 * u(rng) - 1.0) * (half - h) * reach, (2.0 * u(rng) - 1.0) * (half - h) * reach,
                     (2.0 * u(rng) - 1.0) * (half - h) * reach};
        inner = Aabb{c + d - Vec3{h, h, h}, c + d + Vec3{h, h, h}};
      }
      found.clear();
      view.search(inner, found);
      expected.clear();
      grid.query(inner, store, expected, snapshot);
      ASSERT_EQ(found.size(), expected.size()) << "view query " << q << "." << k;
      for (std::size_t i = 0; i < found.size(); ++i) {
        ASSERT_EQ(found[i].id, expected[i].id) << "view query " << q << "." << k;
        ASSERT_EQ(found[i].offset.x, expected[i].offset.x) << "view query " << q << "." << k;
        ASSERT_EQ(found[i].offset.z, expected[i].offset.z) << "view query " << q << "." << k;
      }
    }
  }
}

TEST(FiniteVolumeGrid, SizeLevelsFindExactlyTheGrainsAScanFinds) { check_grid(false); }
TEST(FiniteVolumeGrid, SizeLevelsFindExactlyTheGrainsAScanFindsPeriodic) { check_grid(true); }

}  // namespace
}  // namespace s3d

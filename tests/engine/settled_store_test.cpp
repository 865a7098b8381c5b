// The settled store with grains of different topologies: every grain reads back, through its
// view, exactly what was added — vertices, triangle normals, patch boxes and patch n_y — however
// the runs of the different arrays fall on block boundaries (found by a pack of 1,100 level-3
// grains: the patch n_y array once skipped to a new block at other grains than the patch boxes).
#include <gtest/gtest.h>

#include <algorithm>

#include "icosphere.h"
#include "settled_store.h"

namespace s3d {
namespace {

TEST(SettledStore, MixedTopologiesReadBackExactlyAcrossBlocks) {
  const std::vector<int> levels = {0, 1, 3, 2};
  std::vector<Topology> topologies;
  std::vector<std::vector<Vec3>> unit;
  for (int level : levels) {
    const Icosphere ico = make_icosphere(level);
    topologies.push_back(ico.topology);
    unit.push_back(ico.vertices);
  }
  // Enough grains that every array fills several blocks (~1 MiB each), the patch arrays more than
  // two of their longest: 4,000 grains, 3,000 of them level 3 (80 patches each), in an order
  // that is not periodic.
  const std::uint32_t n = 4000;
  SettledStore store(topologies, n);
  auto topology_of = [&](std::uint32_t g) { return (g * 7 + g / 13) % 4 == 0 ? std::uint32_t(g % 3 == 0 ? 0 : 1 + (g & 2)) : 2u; };
  auto vertices_of = [&](std::uint32_t g) {
    std::vector<Vec3> v = unit[topology_of(g)];
    const double s = 0.1 + 0.001 * (g % 17);
    for (Vec3& p : v) p = Vec3{0.37 * g, 0.01 * g, -0.2 * g} + s * p;
    return v;
  };
  for (std::uint32_t g = 0; g < n; ++g) {
    SettledGrain rec;
    rec.stream_index = g;
    const std::vector<Vec3> v = vertices_of(g);
    ASSERT_EQ(store.add(rec, topology_of(g), v), g);
  }
  ASSERT_EQ(store.size(), n);
  std::size_t checked_patches = 0;
  for (std::uint32_t g = 0; g < n; ++g) {
    const std::vector<Vec3> v = vertices_of(g);
    const Topology& topo = topologies[topology_of(g)];
    const GrainView view = store.view(g);
    ASSERT_EQ(store.topology_id(g), topology_of(g));
    ASSERT_EQ(view.vertex_count(), topo.vertex_count);
    ASSERT_EQ(store.grain(g).stream_index, g);
    for (std::uint32_t i = 0; i < topo.vertex_count; ++i) {
      ASSERT_EQ(view.x[i], v[i].x) << "grain " << g << " vertex " << i;
      ASSERT_EQ(view.y[i], v[i].y) << "grain " << g << " vertex " << i;
      ASSERT_EQ(view.z[i], v[i].z) << "grain " << g << " vertex " << i;
    }
    const std::uint32_t per = view.topology->triangles_per_patch;
    ASSERT_EQ(view.topology->patches * per, topo.triangles.size());
    for (std::uint32_t p = 0; p < view.topology->patches; ++p) {
      Aabb box;
      double max_ny = -1.0;
      for (std::uint32_t t = p * per; t < (p + 1) * per; ++t) {
        const Vec3 normal = triangle_normal(v, topo.triangles[t]);
        ASSERT_EQ(view.nx[t], normal.x);
        ASSERT_EQ(view.ny[t], normal.y);
        ASSERT_EQ(view.nz[t], normal.z);
        max_ny = std::max(max_ny, normal.y);
        for (std::uint32_t k : topo.triangles[t].v) box.grow(v[k]);
      }
      ASSERT_EQ(view.patch_max_ny[p], max_ny) << "grain " << g << " patch " << p;
      ASSERT_EQ(view.patch_bounds[p].lo.x, box.lo.x) << "grain " << g << " patch " << p;
      ASSERT_EQ(view.patch_bounds[p].hi.y, box.hi.y) << "grain " << g << " patch " << p;
      ++checked_patches;
    }
  }
  EXPECT_GT(checked_patches, 100000u);
  EXPECT_EQ(store.max_vertices(), 642u);
}

}  // namespace
}  // namespace s3d

// Analysis (paper section 12): grains that stick out of the box are measured exactly. Checked by
// additivity, which an error in the cut caps cannot survive: the pieces of a grain in the cells of
// any partition of space add up to the whole grain, volume and area alike.
#include <gtest/gtest.h>

#include <cmath>

#include "box_clip.h"
#include "icosphere.h"
#include "morphology.h"
#include "rng.h"
#include "settle3d/analysis.h"

namespace s3d {
namespace {

struct TestGrain {
  std::vector<Vec3> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  MeshProperties props;
};

TestGrain rough_grain(int level, const std::string& type, Vec3 at, std::uint64_t seed) {
  const Icosphere ico = make_icosphere(level);
  Morphology m = morphology_preset(type);
  const ShapeTemplate shape = make_shape_template(ico, m);
  m.roughness = 0.8 * shape.max_roughness;  // some concavity
  Rng rng(seed);
  const GrainPrototype proto = make_prototype(shape, ico.topology, m, 1.0, rng);
  TestGrain g;
  for (const Vec3& v : proto.vertices) g.vertices.push_back(v + at);
  for (const Triangle& t : ico.topology.triangles) g.triangles.push_back({t.v[0], t.v[1], t.v[2]});
  g.props = compute_properties(g.vertices, ico.topology);
  return g;
}

TEST(BoxClip, WholeGrainInsideIsMeasuredWhole) {
  const TestGrain g = rough_grain(2, "quartz", {0.3, 0.2, -0.1}, 1);
  Aabb box{{-10, -10, -10}, {10, 10, 10}};
  const InsideMeasure m = measure_inside_box(g.vertices, g.triangles, box);
  EXPECT_NEAR(m.volume, g.props.volume, 1e-13);
  EXPECT_NEAR(m.area, g.props.area, 1e-13);
  const InsideMeasure none = measure_inside_box(g.vertices, g.triangles, {{5, 5, 5}, {6, 6, 6}});
  EXPECT_EQ(none.volume, 0.0);
  EXPECT_EQ(none.area, 0.0);
}

TEST(BoxClip, PiecesInAPartitionAddUpToTheGrain) {
  for (const char* type : {"quartz", "feldspar", "mica"}) {
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      Rng rng(seed, 99);
      const Vec3 at{rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2)};
      const TestGrain g = rough_grain(2, type, at, seed);
      // 3 x 3 x 3 cells with random inner planes through the grain; the outer cells extend far.
      double cut[3][4];
      for (int k = 0; k < 3; ++k) {
        cut[k][0] = -100.0;
        cut[k][1] = rng.uniform(-0.35, -0.05);
        cut[k][2] = rng.uniform(0.05, 0.35);
        cut[k][3] = 100.0;
      }
      double volume = 0.0, area = 0.0;
      int pieces = 0;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          for (int l = 0; l < 3; ++l) {
            const Aabb cell{{cut[0][i], cut[1][j], cut[2][l]}, {cut[0][i + 1], cut[1][j + 1], cut[2][l + 1]}};
            const InsideMeasure m = measure_inside_box(g.vertices, g.triangles, cell);
            EXPECT_GE(m.volume, -1e-15);
            pieces += m.volume > 1e-9;
            volume += m.volume;
            area += m.area;
          }
      EXPECT_GT(pieces, 8) << type;  // the planes really cut the grain
      EXPECT_NEAR(volume, g.props.volume, 1e-12 * g.props.volume) << type << " seed " << seed;
      EXPECT_NEAR(area, g.props.area, 1e-12 * g.props.area) << type << " seed " << seed;
    }
  }
}

TEST(BoxClip, CubeCutThroughItsCentreHalves) {
  // Central symmetry: any plane through the centre of a cube halves its volume.
  Topology cube;
  cube.vertex_count = 8;
  cube.triangles = {{{0, 1, 2}}, {{0, 2, 3}}, {{4, 6, 5}}, {{4, 7, 6}}, {{0, 5, 1}}, {{0, 4, 5}},
                    {{1, 6, 2}}, {{1, 5, 6}}, {{2, 7, 3}}, {{2, 6, 7}}, {{3, 4, 0}}, {{3, 7, 4}}};
  ASSERT_TRUE(cube.build_edges());
  std::vector<Vec3> v = {{0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {0, 0, 1}, {0, 1, 0}, {1, 1, 0}, {1, 1, 1}, {0, 1, 1}};
  std::vector<std::array<std::uint32_t, 3>> tris;
  for (const Triangle& t : cube.triangles) tris.push_back({t.v[0], t.v[1], t.v[2]});
  ASSERT_NEAR(compute_properties(v, cube).volume, 1.0, 1e-15);
  const InsideMeasure half = measure_inside_box(v, tris, {{-1, -1, -1}, {2, 0.5, 2}});
  EXPECT_NEAR(half.volume, 0.5, 1e-15);
  EXPECT_NEAR(half.area, 1.0 + 4 * 0.5, 1e-15);  // bottom face + half of each side
  const InsideMeasure corner = measure_inside_box(v, tris, {{-1, -1, -1}, {0.5, 0.5, 0.5}});
  EXPECT_NEAR(corner.volume, 0.125, 1e-15);
  EXPECT_NEAR(corner.area, 3 * 0.25, 1e-15);
}

TEST(Sorting, SingleSizeIsOneAndTwoSizesInterpolate) {
  const SortingCoefficients one = sorting_coefficients({{0.4, 1.0}, {0.4, 2.0}, {0.4, 0.5}});
  EXPECT_DOUBLE_EQ(one.paper_p75_over_p25, 1.0);
  EXPECT_DOUBLE_EQ(one.trask_sqrt_q3_over_q1, 1.0);
  // Equal masses at 0.2 and 0.6 mm: the cumulative curve passes 25 % at the first grain's centre
  // and 75 % at the second's, so P25 = 0.2 and P75 = 0.6.
  const SortingCoefficients two = sorting_coefficients({{0.6, 1.0}, {0.2, 1.0}});
  EXPECT_DOUBLE_EQ(two.p25_mm, 0.2);
  EXPECT_DOUBLE_EQ(two.p75_mm, 0.6);
  EXPECT_DOUBLE_EQ(two.paper_p75_over_p25, 3.0);
  EXPECT_DOUBLE_EQ(two.trask_sqrt_q3_over_q1, std::sqrt(3.0));
}

TEST(Analysis, PorosityCountsOnlyWhatIsInsideTheBox) {
  // Two cubes of 1 mm3 in a 2 x 2 x 2 box: one inside, one sticking out of the top by half.
  Pack pack;
  pack.scene.box_size = {2.0, 2.0, 2.0};
  GrainKind kind;
  kind.type = "quartz";
  kind.density = 2.0;
  kind.fractions.push_back({"medium_sand", 0.2, 0.63, 100.0});
  pack.scene.grains.push_back(kind);
  pack.shapes = {{8, {{0, 1, 2}, {0, 2, 3}, {4, 6, 5}, {4, 7, 6}, {0, 5, 1}, {0, 4, 5},
                     {1, 6, 2}, {1, 5, 6}, {2, 7, 3}, {2, 6, 7}, {3, 4, 0}, {3, 7, 4}}}};
  const double unit[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {0, 0, 1}, {0, 1, 0}, {1, 1, 0}, {1, 1, 1}, {0, 1, 1}};
  for (double dy : {0.0, 1.5}) {
    for (const auto& p : unit) {
      pack.vertices.push_back(p[0] + 0.5);
      pack.vertices.push_back(p[1] + dy);
      pack.vertices.push_back(p[2] + 0.5);
    }
    PackGrain g;
    g.sieve_diameter = 1.0;
    pack.grains.push_back(g);
  }
  pack.index_vertices();
  const PackAnalysis a = analyze(pack);
  EXPECT_EQ(a.grains_settled, 2u);
  EXPECT_EQ(a.grains_in_box, 2u);
  EXPECT_NEAR(a.grain_volume_mm3, 1.5, 1e-15);
  EXPECT_NEAR(a.inner_surface_mm2, 6.0 + 1.0 + 4 * 0.5, 1e-14);
  EXPECT_NEAR(a.porosity_total, (8.0 - 1.5) / 8.0, 1e-15);
  EXPECT_NEAR(a.porosity_effective, (8.0 - 1.5 - a.inner_surface_mm2 * 0.0004) / 8.0, 1e-15);
  ASSERT_EQ(a.mass_percent.size(), 1u);
  EXPECT_NEAR(a.mass_percent[0].settled_percent, 100.0, 1e-12);
}

}  // namespace
}  // namespace s3d

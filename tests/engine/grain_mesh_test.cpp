// Grains (paper sections 2-4): the icosahedron and its refinements reproduce eq. 1-6 and Table 1;
// morphed grains stay closed, outward-oriented meshes with the documented sieve scaling.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "icosphere.h"
#include "topology.h"
#include "morphology.h"
#include "rng.h"

namespace s3d {
namespace {

constexpr double kPi = std::numbers::pi;

// Table 1 of the paper: volume and area in percent of the circumscribed sphere, to two decimals.
struct Table1Row {
  int level;
  std::uint32_t nodes, edges, faces;
  double volume_percent, area_percent;
};
constexpr Table1Row kTable1[] = {
    {0, 12, 30, 20, 60.55, 76.19},
    {1, 42, 120, 80, 87.35, 92.83},
    {2, 162, 480, 320, 96.62, 98.12},
    {3, 642, 1920, 1280, 99.14, 99.52},
};

TEST(Icosphere, ReproducesTable1) {
  for (const Table1Row& row : kTable1) {
    const Icosphere ico = make_icosphere(row.level);
    EXPECT_EQ(ico.vertices.size(), row.nodes) << "level " << row.level;
    EXPECT_EQ(ico.topology.edges.size(), row.edges) << "level " << row.level;
    EXPECT_EQ(ico.topology.triangles.size(), row.faces) << "level " << row.level;
    const MeshProperties p = compute_properties(ico.vertices, ico.topology);
    const double volume_percent = 100.0 * p.volume / (4.0 / 3.0 * kPi);
    const double area_percent = 100.0 * p.area / (4.0 * kPi);
    // "to the paper's two decimals": rounding our value to two decimals gives the printed one.
    EXPECT_NEAR(std::round(volume_percent * 100.0) / 100.0, row.volume_percent, 1e-9)
        << "level " << row.level << ": " << volume_percent;
    EXPECT_NEAR(std::round(area_percent * 100.0) / 100.0, row.area_percent, 1e-9)
        << "level " << row.level << ": " << area_percent;
  }
}

TEST(Icosphere, CountsFollowEquations4To6AtEveryLevel) {
  for (int n = 0; n <= kMaxRefinement; ++n) {
    const Icosphere ico = make_icosphere(n);
    const std::uint32_t p = 1u << (2 * n);  // 4^n
    EXPECT_EQ(ico.vertices.size(), 10 * p + 2);
    EXPECT_EQ(ico.topology.edges.size(), 30 * p);
    EXPECT_EQ(ico.topology.triangles.size(), 20 * p);
  }
}

TEST(Icosphere, Level0MatchesEquations1To3) {
  // eq. 1: edge a = 4r / sqrt(10 + 2 sqrt 5); eq. 2: A = 5 sqrt(3) a^2; eq. 3: V = 5/12 (3 + sqrt 5) a^3.
  const Icosphere ico = make_icosphere(0);
  const double a = 4.0 / std::sqrt(10.0 + 2.0 * std::sqrt(5.0));
  for (const Edge& e : ico.topology.edges)
    EXPECT_NEAR(kern::norm(ico.vertices[e.v[0]] - ico.vertices[e.v[1]]), a, 1e-14);
  const MeshProperties p = compute_properties(ico.vertices, ico.topology);
  EXPECT_NEAR(p.area, 5.0 * std::sqrt(3.0) * a * a, 1e-13);
  EXPECT_NEAR(p.volume, 5.0 / 12.0 * (3.0 + std::sqrt(5.0)) * a * a * a, 1e-13);
  for (const Vec3& v : ico.vertices) EXPECT_NEAR(kern::norm(v), 1.0, 1e-15);
}

TEST(Icosphere, ClosedAndOutwardAtEveryLevel) {
  for (int n = 0; n <= kMaxRefinement; ++n) {
    Icosphere ico = make_icosphere(n);
    Topology copy = ico.topology;
    EXPECT_TRUE(copy.build_edges()) << "level " << n;
    // Outward: every face normal points away from the centre.
    for (const Triangle& t : ico.topology.triangles) {
      const Vec3 c = (1.0 / 3.0) * (ico.vertices[t.v[0]] + ico.vertices[t.v[1]] + ico.vertices[t.v[2]]);
      ASSERT_GT(kern::dot(triangle_normal(ico.vertices, t), c), 0.0) << "level " << n;
    }
  }
}

TEST(Icosphere, RefinementKeepsChildrenContiguous) {
  // Preselection relies on the four children of triangle t being 4t..4t+3 (settled_store.h):
  // every child's corners must lie within the parent's spherical triangle region.
  const Icosphere coarse = make_icosphere(1), fine = make_icosphere(2);
  for (std::size_t t = 0; t < coarse.topology.triangles.size(); ++t) {
    const Triangle& parent = coarse.topology.triangles[t];
    for (std::size_t k = 0; k < 4; ++k) {
      const Triangle& child = fine.topology.triangles[4 * t + k];
      for (std::uint32_t v : child.v) {
        const Vec3 p = fine.vertices[v];
        // Inside the cone spanned by the parent's corners: same side of all three great circles.
        for (int e = 0; e < 3; ++e) {
          const Vec3 a = coarse.vertices[parent.v[e]], b = coarse.vertices[parent.v[(e + 1) % 3]];
          EXPECT_GE(kern::dot(kern::cross(a, b), p), -1e-12);
        }
      }
    }
  }
}

TEST(MeshProperties, CentroidIsTheSolidCentroid) {
  // A square pyramid far from the origin: its solid centroid lies at a quarter of its height,
  // its vertex mean at a fifth, so the test tells the two apart.
  Topology pyramid;
  pyramid.vertex_count = 5;
  pyramid.triangles = {{{0, 1, 2}}, {{0, 2, 3}}, {{1, 0, 4}}, {{2, 1, 4}}, {{3, 2, 4}}, {{0, 3, 4}}};
  ASSERT_TRUE(pyramid.build_edges());
  const Vec3 off{1000.0, -3.0, 7.0};
  std::vector<Vec3> v = {{-1, 0, -1}, {1, 0, -1}, {1, 0, 1}, {-1, 0, 1}, {0, 3, 0}};
  for (Vec3& p : v) p += off;
  const MeshProperties p = compute_properties(v, pyramid);
  EXPECT_NEAR(p.volume, 4.0 * 3.0 / 3.0, 1e-10);
  EXPECT_NEAR(p.centroid.y - off.y, 0.75, 1e-10);  // a quarter of the height 3
  EXPECT_NEAR(p.centroid.x - off.x, 0.0, 1e-10);
  EXPECT_NEAR(p.centroid.z - off.z, 0.0, 1e-10);
}

class MorphologyTest : public ::testing::TestWithParam<std::string> {};

TEST_P(MorphologyTest, PrototypeIsClosedOutwardScaledToSieveSize) {
  const Icosphere sphere = make_icosphere(2);
  Morphology m = morphology_preset(GetParam());
  const ShapeTemplate shape = make_shape_template(sphere, m);
  m.roughness = 0.5 * shape.max_roughness;
  Rng rng(7, 3);
  const double sieve = 0.37;
  const GrainPrototype proto = make_prototype(shape, sphere.topology, m, sieve, rng);
  // Centre of gravity at the origin.
  const MeshProperties p = compute_properties(proto.vertices, sphere.topology);
  EXPECT_LT(kern::norm(p.centroid), 1e-12 * sieve);
  EXPECT_GT(p.volume, 0.0);
  // Outward orientation: with the grain star-shaped about its CG, each face looks away from it.
  for (const Triangle& t : sphere.topology.triangles) {
    const Vec3 c = (1.0 / 3.0) * (proto.vertices[t.v[0]] + proto.vertices[t.v[1]] + proto.vertices[t.v[2]]);
    ASSERT_GT(kern::dot(triangle_normal(proto.vertices, t), c), 0.0) << GetParam();
  }
  // Without roughness, the intermediate principal extent equals the sieve diameter.
  Morphology smooth = morphology_preset(GetParam());
  const GrainPrototype plain = make_prototype(shape, sphere.topology, smooth, sieve, rng);
  Aabb box;
  for (const Vec3& v : plain.vertices) box.grow(v);
  double e[3] = {box.hi.x - box.lo.x, box.hi.y - box.lo.y, box.hi.z - box.lo.z};
  std::sort(e, e + 3);
  EXPECT_NEAR(e[1], sieve, 1e-12);
  EXPECT_NEAR(plain.properties.max_diameter, max_vertex_distance(plain.vertices), 1e-12);
  EXPECT_GE(plain.bounding_radius * 2.0, plain.properties.max_diameter * (1 - 1e-12));
}

INSTANTIATE_TEST_SUITE_P(Presets, MorphologyTest, ::testing::Values("quartz", "feldspar", "mica"));

TEST(Morphology, FeldsparIsClampedFlatAndMicaIsAPlate) {
  const Icosphere sphere = make_icosphere(2);
  const ShapeTemplate feldspar = make_shape_template(sphere, morphology_preset("feldspar"));
  // Clamping puts many nodes exactly on each border plane: six flat faces.
  const Morphology fm = morphology_preset("feldspar");
  int on_border = 0;
  for (const Vec3& v : feldspar.vertices)
    if (std::fabs(v.x) == fm.clamp[0] * fm.axis_ratios[0]) ++on_border;
  EXPECT_GT(on_border, 10);
  const ShapeTemplate mica = make_shape_template(sphere, morphology_preset("mica"));
  Aabb box;
  for (const Vec3& v : mica.vertices) box.grow(v);
  EXPECT_LT((box.hi.z - box.lo.z) * 3.0, box.hi.x - box.lo.x);  // flat: thickness << width
}

TEST(Morphology, RoughnessIsSeededAndReproducible) {
  const Icosphere sphere = make_icosphere(1);
  Morphology m = morphology_preset("quartz");
  const ShapeTemplate shape = make_shape_template(sphere, m);
  m.roughness = shape.max_roughness;
  Rng a(1, 5), b(1, 5), c(1, 6);
  const auto pa = make_prototype(shape, sphere.topology, m, 0.3, a);
  const auto pb = make_prototype(shape, sphere.topology, m, 0.3, b);
  const auto pc = make_prototype(shape, sphere.topology, m, 0.3, c);
  bool differs = false;
  for (std::size_t i = 0; i < pa.vertices.size(); ++i) {
    EXPECT_EQ(pa.vertices[i].x, pb.vertices[i].x);
    EXPECT_EQ(pa.vertices[i].y, pb.vertices[i].y);
    differs |= pa.vertices[i].x != pc.vertices[i].x;
  }
  EXPECT_TRUE(differs);
}

}  // namespace
}  // namespace s3d

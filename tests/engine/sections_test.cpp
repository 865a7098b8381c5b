// Thin sections, region porosities and contacts, checked against independent computations: a
// Monte Carlo estimate of the section's pore fraction (points tested against the grains' face
// planes), analytic values for cubes, and hand-placed touching grains.
#include <gtest/gtest.h>

#include <cmath>

#include "geometry.h"
#include "rng.h"
#include "settle3d/analysis.h"
#include "settle3d/contacts.h"
#include "settle3d/errors.h"
#include "settle3d/sections.h"
#include "settle3d/simulation.h"

namespace s3d {
namespace {

// Point inside a convex grain: on the inner side of every face plane.
bool inside_convex(const Pack& pack, std::size_t g, const std::array<double, 3>& p) {
  for (const auto& t : pack.triangles_of(g)) {
    const auto a = pack.vertex(g, t[0]), b = pack.vertex(g, t[1]), c = pack.vertex(g, t[2]);
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    if (n[0] * (p[0] - a[0]) + n[1] * (p[1] - a[1]) + n[2] * (p[2] - a[2]) > 0.0) return false;
  }
  return true;
}

TEST(Sections, PorosityMatchesMonteCarloOnEachAxis) {
  // Quartz without roughness is convex, so the face-plane test is an exact inside test.
  Scene scene = load_scene(std::string(SETTLE3D_SCENES) + "/quartz_medium_tr.toml");
  const Pack pack = run_scene(scene);
  Rng rng(77);
  for (Axis a : {Axis::x, Axis::y, Axis::z}) {
    const int ax = static_cast<int>(a);
    const double at = scene.box_origin[ax] + 0.37 * scene.box_size[ax];
    const Section s = cut_section(pack, {a, at});
    const int samples = 20000;
    int pore = 0;
    for (int i = 0; i < samples; ++i) {
      std::array<double, 3> p{};
      for (int k = 0; k < 3; ++k) p[k] = scene.box_origin[k] + rng.uniform01() * scene.box_size[k];
      p[ax] = at;
      bool solid = false;
      for (std::size_t g = 0; g < pack.grains.size() && !solid; ++g) {
        const auto& c = pack.grains[g].cg;
        const double r = pack.grains[g].bounding_radius;
        if (std::fabs(p[0] - c[0]) > r || std::fabs(p[1] - c[1]) > r || std::fabs(p[2] - c[2]) > r) continue;
        solid = inside_convex(pack, g, p);
      }
      pore += !solid;
    }
    const double mc = double(pore) / samples;
    const double sigma = std::sqrt(mc * (1.0 - mc) / samples);
    EXPECT_NEAR(s.porosity, mc, 4.0 * sigma) << axis_name(a) << " exact " << s.porosity << " mc " << mc;
    EXPECT_GT(s.outlines.size(), 5u);
  }
  EXPECT_THROW(cut_section(pack, {Axis::x, scene.box_origin[0] - 0.1}), InputError);
  EXPECT_THROW(cut_section(pack, {Axis::y, scene.box_origin[1] + scene.box_size[1] + 1e-6}), InputError);
}

// A pack of one unit cube at (0.5..1.5)^3 in a 2 mm box, for analytic answers.
Pack cube_pack(Vec3 at) {
  Pack pack;
  pack.scene.box_size = {2.0, 2.0, 2.0};
  GrainKind kind;
  kind.type = "quartz";
  kind.fractions.push_back({"medium_sand", 0.2, 0.63, 100.0});
  pack.scene.grains.push_back(kind);
  pack.shapes = {{8, {{0, 1, 2}, {0, 2, 3}, {4, 6, 5}, {4, 7, 6}, {0, 5, 1}, {0, 4, 5},
                     {1, 6, 2}, {1, 5, 6}, {2, 7, 3}, {2, 6, 7}, {3, 4, 0}, {3, 7, 4}}}};
  const double unit[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {0, 0, 1}, {0, 1, 0}, {1, 1, 0}, {1, 1, 1}, {0, 1, 1}};
  for (const auto& p : unit) {
    pack.vertices.push_back(p[0] + at.x);
    pack.vertices.push_back(p[1] + at.y);
    pack.vertices.push_back(p[2] + at.z);
  }
  PackGrain g;
  g.sieve_diameter = 1.0;
  g.cg = {at.x + 0.5, at.y + 0.5, at.z + 0.5};
  pack.grains.push_back(g);
  return pack;
}

TEST(Sections, CubeSectionsAreExact) {
  const Pack pack = cube_pack({0.5, 0.5, 0.5});
  for (Axis a : {Axis::x, Axis::y, Axis::z}) {
    const Section s = cut_section(pack, {a, 1.2});
    EXPECT_NEAR(s.grain_area_mm2, 1.0, 1e-14) << axis_name(a);
    EXPECT_NEAR(s.porosity, 0.75, 1e-14) << axis_name(a);
    EXPECT_EQ(cut_section(pack, {a, 1.7}).grain_area_mm2, 0.0);
  }
  // Sticking out of the top: only the part inside the box is in the section of an x plane.
  const Pack tall = cube_pack({0.5, 1.5, 0.5});
  EXPECT_NEAR(cut_section(tall, {Axis::x, 1.0}).grain_area_mm2, 0.5, 1e-14);
}

TEST(Regions, WindowAndProfileAreExact) {
  const Pack pack = cube_pack({0.5, 0.25, 0.5});  // y from 0.25 to 1.25
  const RegionPorosity all = porosity_in(pack, {{0, 0, 0}, {2, 2, 2}});
  EXPECT_NEAR(all.porosity, 1.0 - 1.0 / 8.0, 1e-14);
  const RegionPorosity w = porosity_in(pack, interior_window(pack, 0.5));  // (0.5..1.5)^3
  EXPECT_NEAR(w.grain_volume_mm3, 0.75, 1e-14);
  EXPECT_THROW(interior_window(pack, 1.0), InputError);
  EXPECT_THROW(interior_window(pack, -0.1), InputError);
  const PorosityProfile p = porosity_profile(pack, Axis::y, 8);  // slabs of 0.25
  ASSERT_EQ(p.porosity.size(), 8u);
  const double expect[8] = {1.0, 0.75, 0.75, 0.75, 0.75, 1.0, 1.0, 1.0};  // slab area 4, cube 1
  for (int k = 0; k < 8; ++k) EXPECT_NEAR(p.porosity[k], expect[k], 1e-14) << k;
  EXPECT_DOUBLE_EQ(p.centre_mm[0], 0.125);
}

TEST(Contacts, TouchingAndSeparatedGrains) {
  // Two cubes side by side along x: touching face on face, then 1e-3 apart.
  for (double gap : {0.0, 1e-3}) {
    Pack pack = cube_pack({0.2, 0.0, 0.5});
    const Pack other = cube_pack({1.2 + gap, 0.3, 0.5});
    pack.vertices.insert(pack.vertices.end(), other.vertices.begin(), other.vertices.end());
    pack.grains.push_back(other.grains[0]);
    pack.index_vertices();
    const PackContacts c = find_contacts(pack);
    EXPECT_EQ(c.pairs.size(), gap == 0.0 ? 1u : 0u) << gap;
    EXPECT_TRUE(c.per_grain[0].floor);
    EXPECT_FALSE(c.per_grain[1].floor);
    EXPECT_EQ(c.per_grain[1].grains, gap == 0.0 ? 1u : 0u);
  }
}

TEST(Contacts, ThroughThePeriodicSeam) {
  Pack pack = cube_pack({0.0, 0.0, 0.5});
  const Pack other = cube_pack({1.0, 0.0, 0.5});  // x from 1 to 2 = the far side; its image at -1..0
  pack.vertices.insert(pack.vertices.end(), other.vertices.begin(), other.vertices.end());
  pack.grains.push_back(other.grains[0]);
  pack.index_vertices();
  pack.scene.sides = SidesMode::periodic;
  const PackContacts c = find_contacts(pack);
  // They touch at x = 1 directly and at x = 0 through the seam: still one pair of grains.
  EXPECT_EQ(c.pairs.size(), 1u);
  EXPECT_EQ(c.per_grain[0].grains, 1u);
  EXPECT_FALSE(c.per_grain[0].wall);
}

}  // namespace
}  // namespace s3d

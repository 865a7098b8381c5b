// The grain stream reproduces the scene's mass spectrum (paper section 6) and draws sizes,
// orientations and positions as documented (grain_stream.h).
#include <gtest/gtest.h>

#include <cmath>

#include "geometry.h"
#include "grain_library.h"
#include "grain_stream.h"
#include "settle3d/scene.h"

namespace s3d {
namespace {

const char* kThreeFractions = R"(
[box]
size = [3.0, 3.0, 3.0]
[[grain]]
type = "quartz"
mass_percent = { coarse_silt = 5.0, fine_sand = 25.0, medium_sand = 70.0 }
)";

const char* kThreeTypes = R"(
[box]
size = [3.0, 3.0, 3.0]
[[grain]]
type = "quartz"
density = 2.65
mass_percent = { medium_sand = 40.0 }
[[grain]]
type = "feldspar"
density = 2.56
mass_percent = { medium_sand = 30.0, fine_sand = 10.0 }
[[grain]]
type = "mica"
density = 2.8
fractions = [{ min = 0.3, max = 0.3, mass_percent = 20.0 }]
)";

void expect_shares_within(const char* text, double tolerance_pp, int grains) {
  const Scene scene = parse_scene(text, "test.toml");
  const GrainLibrary library(scene);
  GrainStream stream(scene, library);
  for (int i = 0; i < grains; ++i) {
    const GrainSpec g = stream.next();
    const GrainClass& c = library.classes[g.class_id];
    ASSERT_GE(g.prototype.sieve_diameter, c.min_mm);
    ASSERT_LE(g.prototype.sieve_diameter, c.max_mm);
  }
  for (std::size_t c = 0; c < library.classes.size(); ++c) {
    const double share = 100.0 * stream.class_mass()[c] / stream.total_mass();
    EXPECT_NEAR(share, 100.0 * library.classes[c].target_share, tolerance_pp) << "class " << c;
  }
}

TEST(GrainStream, MassSpectrumWithinOnePointAfter10000Grains) {
  expect_shares_within(kThreeFractions, 1.0, 10000);
  expect_shares_within(kThreeTypes, 1.0, 10000);
}

TEST(GrainStream, SameSeedSameStreamOtherSeedOtherStream) {
  const Scene a = parse_scene(kThreeTypes, "a.toml");
  Scene b = a;
  b.seed = 2;
  const GrainLibrary la(a), lb(b);
  GrainStream sa(a, la), sa2(a, la), sb(b, lb);
  int differ = 0;
  for (int i = 0; i < 100; ++i) {
    const GrainSpec x = sa.next(), y = sa2.next(), z = sb.next();
    EXPECT_EQ(x.prototype.sieve_diameter, y.prototype.sieve_diameter);
    EXPECT_EQ(x.x, y.x);
    EXPECT_EQ(x.orientation.w(), y.orientation.w());
    differ += x.x != z.x;
  }
  EXPECT_GT(differ, 90);
}

TEST(GrainStream, GrainsStartInsideTheSideWalls) {
  const Scene scene = parse_scene(kThreeTypes, "test.toml");
  const GrainLibrary library(scene);
  GrainStream stream(scene, library);
  for (int i = 0; i < 2000; ++i) {
    const GrainSpec g = stream.next();
    const Rotation r = Rotation::from_quaternion(g.orientation);
    for (const Vec3& v : g.prototype.vertices) {
      const Vec3 p = r.apply(v);
      ASSERT_GE(g.x + p.x, -1e-12);
      ASSERT_LE(g.x + p.x, 3.0 + 1e-12);
      ASSERT_GE(g.z + p.z, -1e-12);
      ASSERT_LE(g.z + p.z, 3.0 + 1e-12);
    }
  }
}

TEST(UniformRotation, RotatedAxisCoversTheSphereEvenly) {
  // The image of a fixed axis under a uniform rotation is uniform on the sphere: its mean is 0 and
  // each coordinate's square averages 1/3.
  Rng rng(11);
  const int n = 200000;
  double mean[3] = {0, 0, 0}, sq[3] = {0, 0, 0};
  for (int i = 0; i < n; ++i) {
    const Eigen::Quaterniond q = uniform_rotation(rng.uniform01(), rng.uniform01(), rng.uniform01());
    ASSERT_NEAR(q.norm(), 1.0, 1e-12);
    const Eigen::Vector3d v = q * Eigen::Vector3d(0.0, 1.0, 0.0);
    for (int k = 0; k < 3; ++k) {
      mean[k] += v[k] / n;
      sq[k] += v[k] * v[k] / n;
    }
  }
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(mean[k], 0.0, 0.01);  // standard error ~ 0.0013
    EXPECT_NEAR(sq[k], 1.0 / 3.0, 0.01);
  }
}

}  // namespace
}  // namespace s3d

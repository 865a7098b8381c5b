// The hard cases every version must survive (../shared/BRIEF.md). Constructed configurations are
// dropped in a sandbox that checks every intermediate pose (no NaN, no interpenetration by the
// exact checker, no grain below the floor, bounded moves); scene-level cases are whole runs checked
// as packs and compared bit for bit between 1 and 2 threads.
#include <gtest/gtest.h>

#include <cstring>

#include "boundary.h"
#include "rotation_sweep.h"
#include "settle3d/simulation.h"
#include "tests/hard_cases/sandbox.h"
#include "tests/pack/pack_checks.h"

namespace s3d::test {
namespace {

Scene make_scene(const std::string& grain, int refinement, const std::string& extra = "") {
  return parse_scene("[box]\nsize = [3.0, 3.0, 3.0]\n[run]\nrefinement = " + std::to_string(refinement) +
                         "\nprocesses = [\"translation\", \"rotation\"]\n" + extra + "\n[[grain]]\n" + grain,
                     "hard_case.toml");
}

// A regular icosahedron (refinement 0, axis ratios 1:1:1): vertices in known directions.
Scene icosahedra() {
  return make_scene("type = \"quartz\"\naxis_ratios = [1.0, 1.0, 1.0]\nfractions = [{ min = 0.4, max = 0.4, mass_percent = 100.0 }]\n", 0);
}
// Cube-like grains: an equant shape clamped at half its semi-axis has six flat faces along x, y, z.
Scene cubes() {
  return make_scene(
      "type = \"feldspar\"\naxis_ratios = [1.0, 1.0, 1.0]\nclamp = [0.5, 0.5, 0.5]\n"
      "fractions = [{ min = 0.4, max = 0.4, mass_percent = 100.0 }]\n",
      2);
}

double lowest(const GrainSpec& s, const Eigen::Quaterniond& q, Vec3& where) {
  const Rotation r = Rotation::from_quaternion(q);
  double lo = 1e300;
  for (const Vec3& v : s.prototype.vertices) {
    const Vec3 p = r.apply(v);
    if (p.y < lo) {
      lo = p.y;
      where = p;
    }
  }
  return lo;
}

// Settles `s` (posed by q) with its lowest vertex on the floor, its CG above (x, z).
void place_on_floor(Sandbox& box, const GrainSpec& s, const Eigen::Quaterniond& q, double x, double z) {
  Vec3 where{};
  box.place(s, {x, -lowest(s, q, where), z});
}

double highest(const GrainSpec& s, const Eigen::Quaterniond& q, Vec3& where) {
  const Rotation r = Rotation::from_quaternion(q);
  double hi = -1e300;
  for (const Vec3& v : s.prototype.vertices) {
    const Vec3 p = r.apply(v);
    if (p.y > hi) {
      hi = p.y;
      where = p;
    }
  }
  return hi;
}

TEST(HardCases, ApexOnApex) {
  Sandbox box(icosahedra());
  // Settled: a vertex straight up; falling: a vertex straight down, exactly above it.
  GrainSpec probe = box.spec(0.4, Eigen::Quaterniond::Identity(), 0, 0);
  const Vec3 v0 = probe.prototype.vertices[0];
  const Eigen::Quaterniond up = rotation_onto(v0, {0, 1, 0}), down = rotation_onto(v0, {0, -1, 0});
  GrainSpec base = box.spec(0.4, up, 1.5, 1.5);
  Vec3 top{};
  place_on_floor(box, base, up, 1.5, 1.5);
  highest(base, up, top);
  GrainSpec fall = box.spec(0.4, down, 0, 0);
  Vec3 tip{};
  lowest(fall, down, tip);
  fall.x = 1.5 + top.x - tip.x;
  fall.z = 1.5 + top.z - tip.z;
  std::optional<FallingGrain> end;
  const PathwayResult r = box.drop(fall, &end);
  EXPECT_GT(r.rotations, 0u) << "a grain balanced apex on apex must tip";
  // It rolled off: its CG is no longer straight above the settled grain's apex.
  EXPECT_GT(std::hypot(end->cg().x - 1.5, end->cg().z - 1.5), 0.05);
}

TEST(HardCases, FaceOnFaceIsStableAtOnce) {
  Sandbox box(cubes());
  const auto id = Eigen::Quaterniond::Identity();
  GrainSpec base = box.spec(0.4, id, 1.5, 1.5);
  place_on_floor(box, base, id, 1.5, 1.5);
  GrainSpec fall = box.spec(0.4, id, 1.5, 1.5);  // flat bottom face on the flat top face
  const PathwayResult r = box.drop(fall);
  EXPECT_EQ(r.outcome, Outcome::settled);
  EXPECT_EQ(r.rotations, 0u) << "a face landing flat on a face rests on its contact polygon";
}

TEST(HardCases, CgExactlyAboveAnEdgeOfTheSupportPolygon) {
  Sandbox box(cubes());
  const auto id = Eigen::Quaterniond::Identity();
  GrainSpec base = box.spec(0.4, id, 1.5, 1.5);
  place_on_floor(box, base, id, 1.5, 1.5);
  // Shifted by exactly half the top face's width: the contact polygon's edge lies under the CG.
  Aabb b;
  for (const Vec3& v : base.prototype.vertices) b.grow(v);
  GrainSpec fall = box.spec(0.4, id, 1.5 + b.hi.x, 1.5);
  box.drop(fall);  // stable on the edge or tipped off it: either way every pose is checked
}

TEST(HardCases, ParallelEdgesEdgeOnEdge) {
  Sandbox box(cubes());
  // Both cubes turned 45 degrees about x: the falling one's lowest edge lies exactly above and
  // parallel to the settled one's highest edge (collinear projections, A.17 with zero determinant).
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.25 * 3.14159265358979323846, Eigen::Vector3d::UnitX()));
  GrainSpec base = box.spec(0.4, q, 1.5, 1.5);
  place_on_floor(box, base, q, 1.5, 1.5);
  GrainSpec fall = box.spec(0.4, q, 1.5, 1.5);
  const PathwayResult r = box.drop(fall);
  EXPECT_GT(r.rotations, 0u) << "balanced edge on edge, it must tip";
}

TEST(HardCases, VerticalFacesOnlyGraze) {
  Sandbox box(cubes());
  const auto id = Eigen::Quaterniond::Identity();
  GrainSpec base = box.spec(0.4, id, 1.0, 1.5);
  place_on_floor(box, base, id, 1.0, 1.5);
  Aabb b;
  for (const Vec3& v : base.prototype.vertices) b.grow(v);
  // Right beside it: the two grains' vertical faces lie in one plane x = const.
  GrainSpec fall = box.spec(0.4, id, 1.0 + (b.hi.x - b.lo.x), 1.5);
  std::optional<FallingGrain> end;
  box.drop(fall, &end);
  // Sliding down a vertical face does not stop it: it reaches the floor.
  EXPECT_NEAR(end->cg().y + end->offset_bounds().lo.y, 0.0, 1e-12);
}

TEST(HardCases, VertexExactlyAboveAnEdgeAndAVertex) {
  Sandbox box(icosahedra());
  const auto id = Eigen::Quaterniond::Identity();
  GrainSpec base = box.spec(0.4, id, 1.5, 1.5);
  place_on_floor(box, base, id, 1.5, 1.5);
  const Topology& topo = box.topology();
  // The settled grain's highest edge: its midpoint, and its upper end.
  const Rotation r = Rotation::from_quaternion(id);
  double best = -1e300;
  Vec3 mid{}, end_point{};
  for (const Edge& e : topo.edges) {
    const Vec3 a = r.apply(base.prototype.vertices[e.v[0]]), c = r.apply(base.prototype.vertices[e.v[1]]);
    if (a.y + c.y > best) {
      best = a.y + c.y;
      mid = 0.5 * (a + c);
      end_point = a.y > c.y ? a : c;
    }
  }
  for (Vec3 target : {mid, end_point}) {
    const Eigen::Quaterniond down = rotation_onto(base.prototype.vertices[3], {0, -1, 0});
    GrainSpec fall = box.spec(0.3, down, 0, 0);
    Vec3 tip{};
    lowest(fall, down, tip);
    fall.x = 1.5 + target.x - tip.x;
    fall.z = 1.5 + target.z - tip.z;
    box.drop(fall);
  }
}

TEST(HardCases, TwoContactsAtEqualDistance) {
  Sandbox box(icosahedra());
  const auto id = Eigen::Quaterniond::Identity();
  // Two equal grains side by side with a gap; a grain dropped exactly over the middle meets both
  // at the same height, symmetrically.
  GrainSpec a = box.spec(0.4, id, 1.2, 1.5), b = box.spec(0.4, id, 1.8, 1.5);
  place_on_floor(box, a, id, 1.2, 1.5);
  place_on_floor(box, b, id, 1.8, 1.5);
  const Eigen::Quaterniond mirror(Eigen::AngleAxisd(3.14159265358979323846, Eigen::Vector3d::UnitZ()));
  GrainSpec fall = box.spec(0.4, id, 1.5, 1.5);
  box.drop(fall);
  GrainSpec fall2 = box.spec(0.4, mirror, 1.5, 1.5);
  box.drop(fall2);
}

// Scene-level hard cases: whole runs, checked as packs, and identical with 1 and 2 threads.
void expect_robust_run(Scene scene, std::uint64_t grains) {
  scene.max_grains = grains;
  RunOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const Pack a = run_scene(scene, one), b = run_scene(scene, two);
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  EXPECT_EQ(std::memcmp(a.vertices.data(), b.vertices.data(), a.vertices.size() * sizeof(double)), 0)
      << "1 and 2 threads differ";
  for (double v : a.vertices) ASSERT_TRUE(std::isfinite(v));
  EXPECT_EQ(a.stats.forced_stops, 0u);
  expect_no_interpenetration(a);
  expect_every_grain_stable(a);
}

TEST(HardCases, GrainsThirtyTimesApartInSize) {
  expect_robust_run(make_scene("type = \"quartz\"\nfractions = [{ min = 0.6, max = 0.6, mass_percent = 90.0 },"
                               " { min = 0.02, max = 0.02, mass_percent = 10.0 }]\n",
                               1, "[boundaries]\nsides = \"wall\"\n"),
                    1200);
}

TEST(HardCases, MicaPlatesOneToTwenty) {
  expect_robust_run(make_scene("type = \"mica\"\naxis_ratios = [1.0, 1.0, 0.05]\nclamp = [0.9, 0.9, 0.9]\n"
                               "mass_percent = { medium_sand = 100.0 }\n",
                               1),
                    300);
}

TEST(HardCases, RefinementFive) {
  Scene s = make_scene("type = \"quartz\"\nfractions = [{ min = 0.5, max = 0.5, mass_percent = 100.0 }]\n", 5);
  s.box_size = {1.5, 1.5, 1.5};
  expect_robust_run(s, 3);
}

TEST(HardCases, BoxFarFromTheOrigin) {
  Scene s = make_scene("type = \"quartz\"\nmass_percent = { medium_sand = 100.0 }\n", 1,
                       "[boundaries]\nsides = \"periodic\"\n");
  s.box_origin = {1000.0, 0.0, 1000.0};
  expect_robust_run(s, 250);
}

// The rotation sweep's first try (small angles first, with only the moving patches that can meet
// a neighbour's box by then) must give the full sweep's answer: the same angle to the last bit,
// the same obstacle. Cubes lying square make it hard: their faces are their boxes' faces, so a
// patch bound that is too tight drops a patch that meets one (this test fails with the bound at
// half its value). Random poses of a cube above a layer of square cubes, turned about random
// axes through its lowest vertex. The same sweeps with an `enough` angle (the blocked-motion
// search's early stop): an answer at or below it is a contact, so no earlier than the first;
// above it, the first contact itself.
TEST(HardCases, SweepFirstTryFindsWhatTheFullSweepFinds) {
  Sandbox box(cubes());
  const auto id = Eigen::Quaterniond::Identity();
  const GrainSpec probe = box.spec(0.4, id, 0, 0);
  Vec3 where{};
  const double side = highest(probe, id, where) - lowest(probe, id, where);
  double top = 0.0;
  for (int i = -1; i <= 1; ++i)
    for (int k = -1; k <= 1; ++k) {
      const double x = 1.5 + i * 1.05 * side, z = 1.5 + k * 1.05 * side;
      GrainSpec s = box.spec(0.4, id, x, z);
      place_on_floor(box, s, id, x, z);
      top = std::max(top, -lowest(s, id, where) + highest(s, id, where));
    }
  const Boundary boundary = Boundary::of(box.scene());
  RotationSweep with(box.view(), boundary), without(box.view(), boundary, KernelVariant::batched, false);
  RotationSweep::FirstTry always;
  always.min_triangles = 0;  // whatever the default threshold
  with.set_first_try(always);
  RotationSweep early(box.view(), boundary);
  int early_answers = 0, full_answers = 0;
  Rng rng(11);
  const ContactSet none;
  int hits = 0;
  const int trials = 1500;
  for (int trial = 0; trial < trials; ++trial) {
    // Half the falling grains square (face parallel to face), half turned at random.
    Eigen::Quaterniond q = id;
    if (trial % 2 == 1)
      q = Eigen::Quaterniond(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)).normalized();
    const GrainSpec s = box.spec(0.4, q, 0, 0);
    Vec3 low{};
    const double below = lowest(s, q, low);
    const double x = 1.5 + rng.uniform(-1.5, 1.5) * side, z = 1.5 + rng.uniform(-1.5, 1.5) * side;
    const Vec3 cg{x, top - below + rng.uniform(0.0, 0.2) * side, z};
    FallingGrain g(s, box.topology());
    g.set_pose(q, cg);
    const double heading = rng.uniform(0.0, 2.0 * std::numbers::pi);
    RotationAxis axis;
    axis.origin = cg + low;
    axis.direction = kern::normalized(Vec3{std::cos(heading), rng.uniform(-0.3, 0.3), std::sin(heading)});
    const SweepResult a = with.sweep(g, axis, std::numbers::pi, none);
    const SweepResult b = without.sweep(g, axis, std::numbers::pi, none);
    ASSERT_EQ(std::memcmp(&a.angle, &b.angle, sizeof(double)), 0) << "trial " << trial << ": " << a.angle << " vs " << b.angle;
    ASSERT_EQ(a.kind, b.kind) << "trial " << trial;
    ASSERT_EQ(a.other, b.other) << "trial " << trial;
    hits += std::isfinite(a.angle);
    const double enough = rng.uniform(0.0, 0.3);
    const SweepResult e = early.sweep(g, axis, std::numbers::pi, none, enough);
    if (e.angle <= enough) {
      ++early_answers;
      ASSERT_LE(b.angle, e.angle) << "trial " << trial << ": an early answer before the first contact";
    } else {
      ++full_answers;
      ASSERT_EQ(std::memcmp(&e.angle, &b.angle, sizeof(double)), 0) << "trial " << trial << ": " << e.angle << " vs " << b.angle;
      ASSERT_EQ(e.kind, b.kind) << "trial " << trial;
      ASSERT_EQ(e.other, b.other) << "trial " << trial;
    }
  }
  EXPECT_GT(early_answers, 0);
  EXPECT_GT(full_answers, 0);
  EXPECT_GT(hits, trials / 2);
  EXPECT_EQ(with.stats().sweeps, std::uint64_t(trials));
  // Both branches ran: first tries that found the contact, and full sweeps after ones that did not.
  EXPECT_GT(with.stats().second_tries, 0u);
  EXPECT_LT(with.stats().second_tries, std::uint64_t(trials) * 9 / 10);
  EXPECT_EQ(without.stats().second_tries, 0u);
}

}  // namespace
}  // namespace s3d::test

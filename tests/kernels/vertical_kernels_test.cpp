// Tests for the vertical-translation contact kernels (kernels/vertical_point_triangle.h and
// kernels/vertical_edge_edge.h).
//
// Why these tests: every contact the settling engine finds goes through these two closed forms,
// so a wrong sign, a missed edge case or a NaN turns into grains falling through each other. We
// check them three ways:
//  1. random campaigns (>= 100k cases per kernel, plus smaller ones at 2 um / 2 mm scale and far
//     from the origin) against brute-force references that share none of the kernels' formulas
//     (tests/reference/brute_force_vertical.h);
//  2. hand-built degenerate inputs whose exact answers are worked out in the comments;
//  3. the batched SoA twins against the scalar forms, bit for bit, with degenerate lanes mixed in.
// Inputs whose hit/miss decision is legitimately ambiguous (the contact within 1e-9 of a feature
// boundary, or a near-parallel / near-vertical configuration between the kernel's and the
// reference's thresholds) are excluded from the agreement check, counted, and required to be rare.

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <initializer_list>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "kernels/vertical_edge_edge.h"
#include "kernels/vertical_point_triangle.h"
#include "tests/reference/brute_force_vertical.h"

namespace {

using s3d::kern::kNoShift;
using s3d::kern::Vec3;
using s3d::kern::vertical_edge_edge;
using s3d::kern::vertical_point_triangle;
using Real = s3d::ref::Real;

// Agreement: |shift - reference| <= kAgreeRel * scale (scale = configuration extent, floored).
constexpr double kAgreeRel = 1e-9;
// A reference contact this close (relative to the feature size) to a boundary may be decided
// either way by the kernel's inclusive slack; such cases are excluded from the hit/miss check.
constexpr double kBoundaryBand = 1e-9;
// Below this conditioning the closed form legitimately loses more than kAgreeRel accuracy.
constexpr double kIllConditioned = 1e-6;
// Excluded cases must stay rare, or the campaign would test nothing.
constexpr double kMaxExcludedFraction = 1e-3;
// How many individual failures to print before only counting.
constexpr int kMaxReported = 8;

// Uniform doubles from raw 64-bit draws: 53 random mantissa bits, so results do not depend on the
// standard library's distribution implementation.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  double uniform01() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform01(); }
  int below(int n) { return static_cast<int>(uniform01() * n); }

 private:
  std::mt19937_64 engine_;
};

Vec3 random_in_box(Rng& rng) { return {rng.uniform01(), rng.uniform01(), rng.uniform01()}; }

// Scale about the origin, then move horizontally: shifts are y differences, so they scale with
// `scale` and do not change with `offset`.
struct Transform {
  double scale = 1.0;
  double offset = 0.0;
  Vec3 operator()(Vec3 v) const {
    return {v.x * scale + offset, v.y * scale, v.z * scale + offset};
  }
};

double extent(std::initializer_list<Vec3> points) {
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (const Vec3& v : points) {
    const double c[3] = {v.x, v.y, v.z};
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], c[k]);
      hi[k] = std::max(hi[k], c[k]);
    }
  }
  return std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
}

std::string describe(Vec3 v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "{%.17g, %.17g, %.17g}", v.x, v.y, v.z);
  return buf;
}

std::string describe(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

bool is_hit(double shift) { return shift != kNoShift; }

// Bitwise equality; -inf == -inf, and +0 / -0 or differing NaNs would be told apart.
bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

struct CampaignStats {
  long cases = 0, hits = 0, misses = 0;
  long boundary_excluded = 0, ill_conditioned_excluded = 0;
  long parallel_hits = 0;  // edge-edge: hits decided by the overlap (parallel / vertical) branch
  long failures = 0;
};

void report(const char* name, const CampaignStats& st) {
  std::printf("[ campaign ] %-34s cases %7ld  hits %7ld  misses %7ld  boundary-excluded %ld  "
              "ill-conditioned-excluded %ld  parallel-branch hits %ld  failures %ld\n",
              name, st.cases, st.hits, st.misses, st.boundary_excluded,
              st.ill_conditioned_excluded, st.parallel_hits, st.failures);
}

// Hit share must show the sampler is not degenerate (all misses or all hits), and exclusions
// must be rare.
void expect_healthy(const CampaignStats& st) {
  EXPECT_EQ(st.failures, 0);
  EXPECT_GE(st.hits, static_cast<long>(0.30 * st.cases)) << "sampler produces too few hits";
  EXPECT_GE(st.misses, static_cast<long>(0.10 * st.cases)) << "sampler produces too few misses";
  EXPECT_LE(st.boundary_excluded + st.ill_conditioned_excluded,
            static_cast<long>(kMaxExcludedFraction * st.cases));
}

// ---------------------------------------------------------------------------------------------
// Point - triangle: random campaign

struct PointTriangleInput {
  Vec3 p, n0, n1, n2;
};

PointTriangleInput random_point_triangle(Rng& rng) {
  PointTriangleInput in;
  in.n0 = {rng.uniform01(), rng.uniform01(), rng.uniform01()};
  in.n1 = {rng.uniform01(), rng.uniform01(), rng.uniform01()};
  in.n2 = {rng.uniform01(), rng.uniform01(), rng.uniform01()};
  const double kind = rng.uniform01();
  if (kind < 0.15) {
    // Nearly horizontal faces: the tops of settled grains.
    in.n0.y = 0.5 + 0.02 * rng.uniform01();
    in.n1.y = 0.5 + 0.02 * rng.uniform01();
    in.n2.y = 0.5 + 0.02 * rng.uniform01();
  } else if (kind < 0.30) {
    // Steep faces: large slopes amplify any error in the barycentrics.
    in.n0.y *= 5.0;
    in.n1.y *= 5.0;
    in.n2.y *= 5.0;
  }
  if (rng.uniform01() < 0.5) {
    // (x, z) inside the projected triangle, so about half the cases hit.
    double a = rng.uniform01(), b = rng.uniform01();
    if (a + b > 1.0) {
      a = 1.0 - a;
      b = 1.0 - b;
    }
    in.p.x = in.n0.x + a * (in.n1.x - in.n0.x) + b * (in.n2.x - in.n0.x);
    in.p.z = in.n0.z + a * (in.n1.z - in.n0.z) + b * (in.n2.z - in.n0.z);
  } else {
    in.p.x = rng.uniform(-0.25, 1.25);
    in.p.z = rng.uniform(-0.25, 1.25);
  }
  const double ylo = std::min({in.n0.y, in.n1.y, in.n2.y});
  const double yhi = std::max({in.n0.y, in.n1.y, in.n2.y});
  // Mostly above (a falling vertex), sometimes below (a settled vertex under a falling face).
  in.p.y = rng.uniform01() < 0.9 ? yhi + rng.uniform(0.01, 1.0) : ylo - rng.uniform(0.01, 1.0);
  return in;
}

// One case: kernel vs reference. `tol_floor` is the smallest scale the tolerance is relative to.
void check_point_triangle_case(const PointTriangleInput& in, double tol_floor, double offset,
                               CampaignStats& st) {
  ++st.cases;
  const auto k = vertical_point_triangle(in.p, in.n0, in.n1, in.n2);
  const auto r = s3d::ref::brute_force_point_triangle(in.p, in.n0, in.n1, in.n2);
  const double scale = std::max({tol_floor, extent({in.p, in.n0, in.n1, in.n2}), offset});
  const double tol = kAgreeRel * scale;
  const std::string where = "p=" + describe(in.p) + " n0=" + describe(in.n0) +
                            " n1=" + describe(in.n1) + " n2=" + describe(in.n2);
  auto fail = [&](const std::string& what) {
    if (++st.failures <= kMaxReported) ADD_FAILURE() << what << "\n  input: " << where;
  };

  if (std::isnan(k.shift) || std::isnan(k.s) || std::isnan(k.t)) fail("NaN from the kernel");
  if (r.root_missing) fail("reference found the point inside but no root (reference bug)");
  if (std::fabs(r.margin) <= kBoundaryBand * r.size) {
    ++st.boundary_excluded;
    return;
  }
  if (r.conditioning < kIllConditioned) {
    ++st.ill_conditioned_excluded;
    return;
  }
  const bool kernel_hit = is_hit(k.shift);
  kernel_hit ? ++st.hits : ++st.misses;
  if (kernel_hit != r.hit) {
    fail(std::string("hit/miss disagreement: kernel ") + (kernel_hit ? "hit" : "miss") +
         " (shift " + describe(k.shift) + "), reference " + (r.hit ? "hit" : "miss") +
         " (shift " + describe(static_cast<double>(r.shift)) + ")");
    return;
  }
  if (!kernel_hit) return;
  if (!std::isfinite(k.shift)) fail("non-finite hit shift " + describe(k.shift));
  if (std::fabs(k.shift - static_cast<double>(r.shift)) > tol) {
    fail("shift " + describe(k.shift) + " vs reference " + describe(static_cast<double>(r.shift)));
  }
  // The barycentrics must name the same place: n0 + s (n1 - n0) + t (n2 - n0) = p + shift*y.
  const Real s = k.s, t = k.t;
  const Real cx = in.n0.x + s * (Real(in.n1.x) - in.n0.x) + t * (Real(in.n2.x) - in.n0.x);
  const Real cy = in.n0.y + s * (Real(in.n1.y) - in.n0.y) + t * (Real(in.n2.y) - in.n0.y);
  const Real cz = in.n0.z + s * (Real(in.n1.z) - in.n0.z) + t * (Real(in.n2.z) - in.n0.z);
  if (std::fabs(cx - in.p.x) > tol || std::fabs(cy - (in.p.y + r.shift)) > tol ||
      std::fabs(cz - in.p.z) > tol) {
    fail("contact point from (s, t) = (" + describe(k.s) + ", " + describe(k.t) +
         ") is not at p + shift*y");
  }
  if (k.s < -1e-9 || k.t < -1e-9 || k.s + k.t > 1.0 + 1e-9) {
    fail("barycentrics out of range: " + describe(k.s) + ", " + describe(k.t));
  }
}

CampaignStats run_point_triangle_campaign(std::uint64_t seed, long cases, Transform tf,
                                          double tol_floor) {
  Rng rng(seed);
  CampaignStats st;
  for (long i = 0; i < cases; ++i) {
    const PointTriangleInput base = random_point_triangle(rng);
    const PointTriangleInput in{tf(base.p), tf(base.n0), tf(base.n1), tf(base.n2)};
    check_point_triangle_case(in, tol_floor, std::fabs(tf.offset), st);
  }
  return st;
}

TEST(VerticalPointTriangle, RandomAgainstBruteForce) {
  const CampaignStats st = run_point_triangle_campaign(0x5e771e3dULL, 100000, {}, 1.0);
  report("point-triangle unit box", st);
  expect_healthy(st);
}

// 2 um silt and 2 mm gravel (unit: mm): the tolerance is relative to the actual extent here,
// not floored at 1, so a kernel with an absolute epsilon somewhere would fail at 0.002.
TEST(VerticalPointTriangle, RandomAtGrainScales) {
  for (const double scale : {0.002, 2.0}) {
    const CampaignStats st =
        run_point_triangle_campaign(0x51172e5ULL + static_cast<std::uint64_t>(scale * 1000), 20000,
                                    {scale, 0.0}, 0.0);
    report(scale < 1 ? "point-triangle scale 0.002" : "point-triangle scale 2", st);
    expect_healthy(st);
  }
}

// Far from the origin the coordinates carry 1e3 * eps of rounding; results must stay within
// 1e-9 * 1e3 of the reference and of the same configuration near the origin.
TEST(VerticalPointTriangle, RandomFarFromOrigin) {
  const Transform far{1.0, 1e3};
  const CampaignStats st = run_point_triangle_campaign(0xfa7ULL, 20000, far, 1.0);
  report("point-triangle offset 1e3", st);
  expect_healthy(st);

  Rng rng(0xfa7ULL);
  long compared = 0, differing = 0;
  for (int i = 0; i < 20000; ++i) {
    const PointTriangleInput near = random_point_triangle(rng);
    const auto ref = s3d::ref::brute_force_point_triangle(far(near.p), far(near.n0), far(near.n1),
                                                          far(near.n2));
    if (std::fabs(ref.margin) <= kBoundaryBand * ref.size || ref.conditioning < kIllConditioned)
      continue;
    const auto a = vertical_point_triangle(near.p, near.n0, near.n1, near.n2);
    const auto b = vertical_point_triangle(far(near.p), far(near.n0), far(near.n1), far(near.n2));
    ++compared;
    const bool same = is_hit(a.shift) == is_hit(b.shift) &&
                      (!is_hit(a.shift) || std::fabs(a.shift - b.shift) <= kAgreeRel * 1e3);
    if (!same && ++differing <= kMaxReported) {
      ADD_FAILURE() << "near " << describe(a.shift) << " vs far " << describe(b.shift)
                    << " for p=" << describe(near.p) << " n0=" << describe(near.n0)
                    << " n1=" << describe(near.n1) << " n2=" << describe(near.n2);
    }
  }
  EXPECT_EQ(differing, 0);
  EXPECT_GE(compared, 19000);
}

// ---------------------------------------------------------------------------------------------
// Point - triangle: hand-built cases with exact answers

struct PointTriangleCase {
  const char* name;
  Vec3 p, n0, n1, n2;
  bool hit;
  double shift = 0.0;             // expected at scale 1
  std::optional<double> s = {}, t = {};
};

// Base triangle used by most cases: plane y = 0.5 x + 0.25 z over the projected right triangle
// (0,0), (1,0), (0,1) in (x, z). With n10 = (1, ., 0) and n20 = (0, ., 1) the barycentrics are
// simply s = x and t = z, so every expected value below is exact in binary.
constexpr Vec3 kA{0, 0, 0}, kB{1, 0.5, 0}, kC{0, 0.25, 1};

std::vector<PointTriangleCase> point_triangle_cases() {
  return {
      // Interior: y = 0.125 + 0.0625 = 0.1875, shift = 0.1875 - 2.
      {"interior", {0.25, 2, 0.25}, kA, kB, kC, true, -1.8125, 0.25, 0.25},
      // Below the face: the shift is positive.
      {"below", {0.25, -1, 0.25}, kA, kB, kC, true, 1.1875, 0.25, 0.25},
      // Midpoint of edge n1-n2 (s + t = 1): y = (0.5 + 0.25) / 2 = 0.375.
      {"edge s+t=1", {0.5, 3, 0.5}, kA, kB, kC, true, -2.625, 0.5, 0.5},
      // On edge n0-n1 (t = 0): y = 0.5 * 0.75.
      {"edge t=0", {0.75, 1, 0}, kA, kB, kC, true, -0.625, 0.75, 0.0},
      // On edge n0-n2 (s = 0): y = 0.25 * 0.5.
      {"edge s=0", {0, 1, 0.5}, kA, kB, kC, true, -0.875, 0.0, 0.5},
      {"vertex n0 (s=0,t=0)", {0, 1, 0}, kA, kB, kC, true, -1.0, 0.0, 0.0},
      {"vertex n1 (s=1,t=0)", {1, 1, 0}, kA, kB, kC, true, -0.5, 1.0, 0.0},
      {"vertex n2 (s=0,t=1)", {0, 1, 1}, kA, kB, kC, true, -0.75, 0.0, 1.0},
      // Outside the hypotenuse by 1e-6 and by 1e-10 (s + t = 1 + 2e-10): both far beyond the
      // 1e-12 slack, so a slack that grew would be caught.
      {"outside edge by 1e-6", {0.5 + 1e-6, 1, 0.5 + 1e-6}, kA, kB, kC, false},
      {"outside edge by 1e-10", {0.5 + 1e-10, 1, 0.5 + 1e-10}, kA, kB, kC, false},
      {"outside corner by 1e-10", {-1e-10, 1, -1e-10}, kA, kB, kC, false},
      {"far outside", {2, 1, 2}, kA, kB, kC, false},
      // Clockwise projection (corners swapped): x = 0.5, z = 0.25 gives y = 0.3125; with n1 and
      // n2 swapped the roles of s and t swap as well.
      {"clockwise", {0.5, 2, 0.25}, kA, kC, kB, true, -1.6875, 0.25, 0.5},
      // Horizontal face at y = 0.7: the shift is exactly 0.7 - 2 whatever (s, t).
      {"horizontal", {0.25, 2, 0.5}, {0, 0.7, 0}, {1, 0.7, 0}, {0, 0.7, 1}, true, 0.7 - 2.0,
       0.25, 0.5},
      // Vertical face in the plane z = 0.5: seen edge-on, even with p on its projected line.
      {"vertical, p on its line", {0.5, 2, 0.5}, {0, 0, 0.5}, {1, 0, 0.5}, {0.5, 1, 0.5}, false},
      {"vertical, p beside it", {0.5, 2, 0.6}, {0, 0, 0.5}, {1, 0, 0.5}, {0.5, 1, 0.5}, false},
      // Vertical face in the diagonal plane x = z.
      {"vertical diagonal", {0.5, 2, 0.5}, {0, 0, 0}, {1, 0, 1}, {0.5, 1, 0.5}, false},
      // Sliver, 2^-20 (about 1e-6) thick in z; dyadic so that the far-from-origin variant is
      // the same triangle. x = 0.5, z = 2^-21 gives t = z / 2^-20 = 0.5 and s = x - 0.5 t = 0.25;
      // y = 0.2 t = 0.1.
      {"sliver", {0.5, 1, 0x1p-21}, {0, 0, 0}, {1, 0, 0}, {0.5, 0.2, 0x1p-20}, true, 0.1 - 1.0,
       0.25, 0.5},
      // Collinear corners (zero area, not vertical): no interior.
      {"collinear corners", {0.5, 1, 0}, {0, 0, 0}, {1, 0.5, 0}, {0.5, 0.25, 0}, false},
      {"coincident corners", {0.5, 1, 0.5}, {0.5, 0, 0.5}, {0.5, 0, 0.5}, {0.5, 0, 0.5}, false},
  };
}

void run_point_triangle_cases(Transform tf, double tol_shift, double tol_param) {
  for (const PointTriangleCase& c : point_triangle_cases()) {
    SCOPED_TRACE(std::string(c.name) + " (scale " + describe(tf.scale) + ", offset " +
                 describe(tf.offset) + ")");
    const Vec3 p = tf(c.p), n0 = tf(c.n0), n1 = tf(c.n1), n2 = tf(c.n2);
    const auto k = vertical_point_triangle(p, n0, n1, n2);
    EXPECT_FALSE(std::isnan(k.shift) || std::isnan(k.s) || std::isnan(k.t));
    ASSERT_EQ(is_hit(k.shift), c.hit) << "shift " << describe(k.shift);
    if (!c.hit) {
      EXPECT_TRUE(same_bits(k.shift, kNoShift));
      continue;
    }
    EXPECT_NEAR(k.shift, c.shift * tf.scale, tol_shift);
    if (c.s) {
      EXPECT_NEAR(k.s, *c.s, tol_param);
    }
    if (c.t) {
      EXPECT_NEAR(k.t, *c.t, tol_param);
    }
    // The vertical batch twin sees the same single triangle.
    const s3d::kern::TriangleSoA soa{&n0.x, &n0.y, &n0.z, &n1.x, &n1.y, &n1.z, &n2.x, &n2.y, &n2.z};
    double out = 0.0;
    s3d::kern::vertical_point_triangle_batch(p, soa, 1, &out);
    EXPECT_TRUE(same_bits(out, k.shift)) << describe(out) << " vs " << describe(k.shift);
  }
}

TEST(VerticalPointTriangle, HandBuiltCases) { run_point_triangle_cases({}, 1e-15, 1e-15); }

TEST(VerticalPointTriangle, HandBuiltCasesFarFromOrigin) {
  run_point_triangle_cases({1.0, 1e3}, kAgreeRel * 1e3, 1e-9);
}

TEST(VerticalPointTriangle, HandBuiltCasesAtGrainScales) {
  // 2 um: the tolerance stays relative (1e-12 of the feature), not absolute.
  run_point_triangle_cases({0.002, 0.0}, 1e-12 * 0.002, 1e-9);
  run_point_triangle_cases({2.0, 0.0}, 1e-12 * 2.0, 1e-9);
}

// The inclusive slack exists so that a contact on an edge or corner shared by two faces is found
// by both of them and cannot slip between them. Here the point lies on the shared edge (or corner)
// only up to rounding, with non-dyadic coordinates, so the exact cases above cannot stand in
// for it: both faces must report the hit, at the edge's height.
// A needle (or vertical) triangle must get the same verdict whichever corner is listed first:
// the degeneracy test compares the projected area with the edge lengths, not the angle at n0.
TEST(VerticalPointTriangle, DegeneracyVerdictIndependentOfCornerOrder) {
  for (double thickness : {1e-11, 1e-9, 1e-6, 1e-3}) {
    const Vec3 a{0, 0, 0}, b{1, 0, 0}, c{1, 0, thickness};
    const Vec3 p{0.99, 1, 0.495 * thickness};
    const double r0 = vertical_point_triangle(p, a, b, c).shift;
    const double r1 = vertical_point_triangle(p, b, c, a).shift;
    const double r2 = vertical_point_triangle(p, c, a, b).shift;
    EXPECT_EQ(r0 == kNoShift, r1 == kNoShift) << "thickness " << thickness;
    EXPECT_EQ(r0 == kNoShift, r2 == kNoShift) << "thickness " << thickness;
    if (r0 != kNoShift) {
      EXPECT_NEAR(r0, -1.0, 1e-12);
      EXPECT_NEAR(r1, -1.0, 1e-12);
      EXPECT_NEAR(r2, -1.0, 1e-12);
    }
  }
}

TEST(VerticalPointTriangle, SharedEdgeAndCornerHitBothFaces) {
  Rng rng(0x5ba4edULL);
  long edge_cases = 0, corner_cases = 0, failures = 0;
  for (int i = 0; i < 20000; ++i) {
    const Vec3 a = random_in_box(rng), b = random_in_box(rng);
    const double ex = b.x - a.x, ez = b.z - a.z;
    if (ex * ex + ez * ez < 0.01) continue;  // keep the faces well conditioned
    // Opposite corners on either side of the edge's projection, well away from it.
    const double mx = 0.5 * (a.x + b.x), mz = 0.5 * (a.z + b.z);
    const double side_c = rng.uniform(0.2, 1.0), side_d = rng.uniform(0.2, 1.0);
    const double along_c = rng.uniform(-0.5, 0.5), along_d = rng.uniform(-0.5, 0.5);
    const Vec3 c{mx - side_c * ez + along_c * ex, rng.uniform01(), mz + side_c * ex + along_c * ez};
    const Vec3 d{mx + side_d * ez + along_d * ex, rng.uniform01(), mz - side_d * ex + along_d * ez};
    const bool at_corner = rng.uniform01() < 0.2;
    const double u = at_corner ? 0.0 : rng.uniform01();
    const Vec3 p{a.x + u * (b.x - a.x), 2.0, a.z + u * (b.z - a.z)};
    const double expected = a.y + u * (b.y - a.y) - p.y;
    at_corner ? ++corner_cases : ++edge_cases;
    // Vertex order varies between the two faces, as it does in a mesh.
    const s3d::kern::VerticalPointTriangleHit faces[] = {vertical_point_triangle(p, a, b, c),
                                                         vertical_point_triangle(p, b, a, d),
                                                         vertical_point_triangle(p, d, b, a)};
    for (const auto& k : faces) {
      const bool ok = is_hit(k.shift) && std::fabs(k.shift - expected) <= kAgreeRel * 2.0;
      if (!ok && ++failures <= kMaxReported) {
        ADD_FAILURE() << "shared " << (at_corner ? "corner" : "edge") << ": shift "
                      << describe(k.shift) << ", expected " << describe(expected)
                      << " for p=" << describe(p) << " a=" << describe(a) << " b=" << describe(b)
                      << " c=" << describe(c) << " d=" << describe(d);
      }
    }
  }
  std::printf("[ shared   ] point-triangle edge cases %ld, corner cases %ld\n", edge_cases,
              corner_cases);
  EXPECT_EQ(failures, 0);
  EXPECT_GE(edge_cases, 10000);
}

// ---------------------------------------------------------------------------------------------
// Edge - edge: random campaign

struct EdgeEdgeInput {
  Vec3 m0, m1, n0, n1;
};

// A moving segment above height `floor`, with random y at each end (so it is tilted).
void lift_above(Rng& rng, double floor, Vec3& a, Vec3& b) {
  a.y = floor + rng.uniform(0.01, 1.0);
  b.y = floor + rng.uniform(0.01, 1.0);
}

EdgeEdgeInput random_edge_edge(Rng& rng) {
  EdgeEdgeInput in;
  in.n0 = random_in_box(rng);
  in.n1 = random_in_box(rng);
  const double n_top = std::max(in.n0.y, in.n1.y);
  const double kind = rng.uniform01();
  if (kind < 0.55) {
    // Constructed to cross: pick a point on n's projection and run m through it.
    const double tc = rng.uniform01(), sc = rng.uniform01();
    const double cx = in.n0.x + tc * (in.n1.x - in.n0.x), cz = in.n0.z + tc * (in.n1.z - in.n0.z);
    const double angle = rng.uniform(0.0, 6.283185307179586), len = rng.uniform(0.1, 1.0);
    const double dx = len * std::cos(angle), dz = len * std::sin(angle);
    in.m0 = {cx - sc * dx, 0.0, cz - sc * dz};
    in.m1 = {in.m0.x + dx, 0.0, in.m0.z + dz};
    lift_above(rng, n_top, in.m0, in.m1);
  } else if (kind < 0.80) {
    // Unconstrained: mostly misses.
    in.m0 = random_in_box(rng);
    in.m1 = random_in_box(rng);
    lift_above(rng, n_top, in.m0, in.m1);
  } else if (kind < 0.88) {
    // Collinear projections. Half on a line z = const (exactly collinear), half on a diagonal
    // line (collinear up to rounding). Overlapping or not, at random.
    const bool axis = rng.uniform01() < 0.5;
    const double c = rng.uniform01(), slope = rng.uniform(-2.0, 2.0);
    auto on_line = [&](double x) { return axis ? c : c + slope * x; };
    const double a0 = rng.uniform01(), b0 = rng.uniform01();
    const double a1 = a0 + rng.uniform(0.3, 0.8) * (rng.uniform01() < 0.5 ? -1 : 1);
    const double b1 = b0 + rng.uniform(0.3, 0.8) * (rng.uniform01() < 0.5 ? -1 : 1);
    in.n0 = {b0, rng.uniform01(), on_line(b0)};
    in.n1 = {b1, rng.uniform01(), on_line(b1)};
    in.m0 = {a0, 0.0, on_line(a0)};
    in.m1 = {a1, 0.0, on_line(a1)};
    lift_above(rng, std::max(in.n0.y, in.n1.y), in.m0, in.m1);
  } else if (kind < 0.92) {
    // Parallel projections, laterally apart: never a hit.
    const double dx = rng.uniform(-1.0, 1.0), dz = rng.uniform(-1.0, 1.0);
    const double gap = rng.uniform(1e-3, 0.1);
    in.n1 = {in.n0.x + dx, in.n1.y, in.n0.z + dz};
    const double inv = 1.0 / std::sqrt(dx * dx + dz * dz);
    const double a = rng.uniform(-0.5, 0.5), b = rng.uniform(0.5, 1.5);
    in.m0 = {in.n0.x + a * dx - gap * dz * inv, 0.0, in.n0.z + a * dz + gap * dx * inv};
    in.m1 = {in.m0.x + b * dx, 0.0, in.m0.z + b * dz};
    lift_above(rng, std::max(in.n0.y, in.n1.y), in.m0, in.m1);
  } else if (kind < 0.96) {
    // Vertical moving segment, standing on n's projection half the time.
    const double tc = rng.uniform01();
    const bool on = rng.uniform01() < 0.5;
    const double x = on ? in.n0.x + tc * (in.n1.x - in.n0.x) : rng.uniform01();
    const double z = on ? in.n0.z + tc * (in.n1.z - in.n0.z) : rng.uniform01();
    in.m0 = {x, 0.0, z};
    in.m1 = {x, 0.0, z};
    lift_above(rng, n_top, in.m0, in.m1);
  } else if (kind < 0.98) {
    // Vertical fixed segment under a random moving one, under it half the time.
    in.m0 = random_in_box(rng);
    in.m1 = random_in_box(rng);
    const double sc = rng.uniform01();
    const bool on = rng.uniform01() < 0.5;
    const double x = on ? in.m0.x + sc * (in.m1.x - in.m0.x) : rng.uniform01();
    const double z = on ? in.m0.z + sc * (in.m1.z - in.m0.z) : rng.uniform01();
    in.n0 = {x, rng.uniform01(), z};
    in.n1 = {x, rng.uniform01(), z};
    lift_above(rng, std::max(in.n0.y, in.n1.y), in.m0, in.m1);
  } else {
    // Both vertical, at the same (x, z) half the time.
    const double x = rng.uniform01(), z = rng.uniform01();
    in.n0 = {x, in.n0.y, z};
    in.n1 = {x, in.n1.y, z};
    const bool same = rng.uniform01() < 0.5;
    in.m0 = same ? Vec3{x, 0.0, z} : Vec3{rng.uniform01(), 0.0, rng.uniform01()};
    in.m1 = {in.m0.x, 0.0, in.m0.z};
    lift_above(rng, std::max(in.n0.y, in.n1.y), in.m0, in.m1);
  }
  // A settled segment above a falling one happens too (the roles are swapped by the caller).
  if (rng.uniform01() < 0.1) {
    const double drop = std::max(in.m0.y, in.m1.y) + rng.uniform(0.01, 1.0);
    in.m0.y -= drop;
    in.m1.y -= drop;
  }
  return in;
}

void check_edge_edge_case(const EdgeEdgeInput& in, double tol_floor, double offset,
                          CampaignStats& st) {
  ++st.cases;
  const auto k = vertical_edge_edge(in.m0, in.m1, in.n0, in.n1);
  const auto r = s3d::ref::brute_force_edge_edge(in.m0, in.m1, in.n0, in.n1);
  const double scale = std::max({tol_floor, extent({in.m0, in.m1, in.n0, in.n1}), offset});
  const double tol = kAgreeRel * scale;
  const std::string where = "m0=" + describe(in.m0) + " m1=" + describe(in.m1) +
                            " n0=" + describe(in.n0) + " n1=" + describe(in.n1);
  auto fail = [&](const std::string& what) {
    if (++st.failures <= kMaxReported) ADD_FAILURE() << what << "\n  input: " << where;
  };

  if (std::isnan(k.shift) || std::isnan(k.s) || std::isnan(k.t)) fail("NaN from the kernel");
  if (r.root_missing) fail("reference found a crossing but no root (reference bug)");
  if (std::fabs(r.margin) <= kBoundaryBand * r.size) {
    ++st.boundary_excluded;
    return;
  }
  if (r.near_tolerance || (!r.parallel && r.conditioning < kIllConditioned)) {
    ++st.ill_conditioned_excluded;
    return;
  }
  const bool kernel_hit = is_hit(k.shift);
  kernel_hit ? ++st.hits : ++st.misses;
  if (kernel_hit && r.parallel) ++st.parallel_hits;
  if (kernel_hit != r.hit) {
    fail(std::string("hit/miss disagreement: kernel ") + (kernel_hit ? "hit" : "miss") +
         " (shift " + describe(k.shift) + "), reference " + (r.hit ? "hit" : "miss") +
         " (shift " + describe(static_cast<double>(r.shift)) + ")" +
         (r.parallel ? " [overlap branch]" : ""));
    return;
  }
  if (!kernel_hit) return;
  if (!std::isfinite(k.shift)) fail("non-finite hit shift " + describe(k.shift));
  if (std::fabs(k.shift - static_cast<double>(r.shift)) > tol) {
    fail("shift " + describe(k.shift) + " vs reference " + describe(static_cast<double>(r.shift)) +
         (r.parallel ? " [overlap branch]" : ""));
  }
  // (s, t) must name one place: the lifted moving point coincides with the fixed one.
  const Real s = k.s, t = k.t;
  const Real mx = in.m0.x + s * (Real(in.m1.x) - in.m0.x);
  const Real my = in.m0.y + s * (Real(in.m1.y) - in.m0.y) + r.shift;
  const Real mz = in.m0.z + s * (Real(in.m1.z) - in.m0.z);
  const Real nx = in.n0.x + t * (Real(in.n1.x) - in.n0.x);
  const Real ny = in.n0.y + t * (Real(in.n1.y) - in.n0.y);
  const Real nz = in.n0.z + t * (Real(in.n1.z) - in.n0.z);
  if (std::fabs(mx - nx) > tol || std::fabs(my - ny) > tol || std::fabs(mz - nz) > tol) {
    fail("contact points from (s, t) = (" + describe(k.s) + ", " + describe(k.t) +
         ") do not coincide");
  }
  if (k.s < -1e-9 || k.s > 1.0 + 1e-9 || k.t < -1e-9 || k.t > 1.0 + 1e-9) {
    fail("parameters out of range: " + describe(k.s) + ", " + describe(k.t));
  }
}

CampaignStats run_edge_edge_campaign(std::uint64_t seed, long cases, Transform tf,
                                     double tol_floor) {
  Rng rng(seed);
  CampaignStats st;
  for (long i = 0; i < cases; ++i) {
    const EdgeEdgeInput base = random_edge_edge(rng);
    const EdgeEdgeInput in{tf(base.m0), tf(base.m1), tf(base.n0), tf(base.n1)};
    check_edge_edge_case(in, tol_floor, std::fabs(tf.offset), st);
  }
  return st;
}

void expect_edge_edge_healthy(const CampaignStats& st) {
  expect_healthy(st);
  // The collinear and vertical families must really reach the overlap branch with hits.
  EXPECT_GE(st.parallel_hits, static_cast<long>(0.03 * st.cases));
}

TEST(VerticalEdgeEdge, RandomAgainstBruteForce) {
  const CampaignStats st = run_edge_edge_campaign(0xed9eed9eULL, 100000, {}, 1.0);
  report("edge-edge unit box", st);
  expect_edge_edge_healthy(st);
}

TEST(VerticalEdgeEdge, RandomAtGrainScales) {
  for (const double scale : {0.002, 2.0}) {
    const CampaignStats st =
        run_edge_edge_campaign(0xed5ca1eULL + static_cast<std::uint64_t>(scale * 1000), 20000,
                               {scale, 0.0}, 0.0);
    report(scale < 1 ? "edge-edge scale 0.002" : "edge-edge scale 2", st);
    expect_edge_edge_healthy(st);
  }
}

TEST(VerticalEdgeEdge, RandomFarFromOrigin) {
  const Transform far{1.0, 1e3};
  const CampaignStats st = run_edge_edge_campaign(0xfa7edULL, 20000, far, 1.0);
  report("edge-edge offset 1e3", st);
  expect_edge_edge_healthy(st);

  Rng rng(0xfa7edULL);
  long compared = 0, differing = 0;
  for (int i = 0; i < 20000; ++i) {
    const EdgeEdgeInput near = random_edge_edge(rng);
    const auto ref =
        s3d::ref::brute_force_edge_edge(far(near.m0), far(near.m1), far(near.n0), far(near.n1));
    if (std::fabs(ref.margin) <= kBoundaryBand * ref.size || ref.near_tolerance ||
        (!ref.parallel && ref.conditioning < kIllConditioned))
      continue;
    const auto a = vertical_edge_edge(near.m0, near.m1, near.n0, near.n1);
    const auto b = vertical_edge_edge(far(near.m0), far(near.m1), far(near.n0), far(near.n1));
    ++compared;
    const bool same = is_hit(a.shift) == is_hit(b.shift) &&
                      (!is_hit(a.shift) || std::fabs(a.shift - b.shift) <= kAgreeRel * 1e3);
    if (!same && ++differing <= kMaxReported) {
      ADD_FAILURE() << "near " << describe(a.shift) << " vs far " << describe(b.shift)
                    << " for m0=" << describe(near.m0) << " m1=" << describe(near.m1)
                    << " n0=" << describe(near.n0) << " n1=" << describe(near.n1);
    }
  }
  EXPECT_EQ(differing, 0);
  EXPECT_GE(compared, 19000);
}

// ---------------------------------------------------------------------------------------------
// Edge - edge: hand-built cases with exact answers

struct EdgeEdgeCase {
  const char* name;
  Vec3 m0, m1, n0, n1;
  bool hit;
  double shift = 0.0;  // expected at scale 1
  std::optional<double> s = {}, t = {};
};

std::vector<EdgeEdgeCase> edge_edge_cases() {
  return {
      // Projections cross at (0.5, 0.5), the middle of both: y_n = 0.5, y_m = 3.
      {"crossing", {0, 3, 0}, {1, 3, 1}, {0, 0, 1}, {1, 1, 0}, true, -2.5, 0.5, 0.5},
      // Same, moving segment tilted: y_m = 3.5 at its middle.
      {"crossing tilted", {0, 3, 0}, {1, 4, 1}, {0, 0, 1}, {1, 1, 0}, true, -3.0, 0.5, 0.5},
      // Moving segment below the fixed one: positive shift 0.5 - (-1).
      {"crossing below", {0, -1, 0}, {1, -1, 1}, {0, 0, 1}, {1, 1, 0}, true, 1.5, 0.5, 0.5},
      // m0 projects exactly onto n1 (s = 0, t = 1): y_n = 1, y_m = 3.
      {"endpoints s=0 t=1", {0.5, 3, 0.5}, {1.5, 3, 0.5}, {0, 0, 0}, {0.5, 1, 0.5}, true, -2.0,
       0.0, 1.0},
      // m1 onto n0 (s = 1, t = 0): y_n = 1, y_m = 2.
      {"endpoints s=1 t=0", {1.5, 3, 0.5}, {0.5, 2, 0.5}, {0.5, 1, 0.5}, {0, 0, 0}, true, -1.0,
       1.0, 0.0},
      // T junction: m0 on the middle of n (s = 0, t = 0.5).
      {"T junction", {0.5, 3, 0.5}, {0.5, 3, 1.5}, {0, 1, 0.5}, {1, 1, 0.5}, true, -2.0, 0.0, 0.5},
      // n's projection z = 0.5 + x never reaches m's line z = 0 for x in [0, 1].
      {"miss", {0, 3, 0}, {1, 3, 0}, {0, 0, 0.5}, {1, 0, 1.5}, false},
      // m stops 1e-6 / 1e-10 short of n's line x = 1 (s = 1 + 1e-10 at the crossing).
      {"near miss 1e-6", {0, 3, 0.5}, {1 - 1e-6, 3, 0.5}, {1, 0, 0}, {1, 0, 1}, false},
      {"near miss 1e-10", {0, 3, 0.5}, {1 - 1e-10, 3, 0.5}, {1, 0, 0}, {1, 0, 1}, false},
      // m crosses n's line 1e-10 beyond n's end n1 = (1, ., 1).
      {"past the end 1e-10", {0, 3, 1 + 1e-10}, {2, 3, 1 + 1e-10}, {1, 0, 0}, {1, 0, 1}, false},
      {"parallel apart", {0, 2, 0}, {1, 2, 0}, {0, 0, 0.5}, {1, 0, 0.5}, false},
      {"parallel apart diagonal", {0, 2, 0}, {1, 2, 1}, {0.5, 0, 0}, {1.5, 0, 1}, false},
      // Collinear on z = 0. m: y = 2 - x/2 on [0, 2]; n: y = (x - 1)/2 on [1, 3]. Overlap [1, 2]:
      // gap y_n - y_m is 0 - 1.5 = -1.5 at x = 1 and 0.5 - 1 = -0.5 at x = 2. First touch: the
      // larger, -0.5, at m1 (s = 1) over the middle of n (t = 0.5).
      {"collinear overlap", {0, 2, 0}, {2, 1, 0}, {1, 0, 0}, {3, 1, 0}, true, -0.5, 1.0, 0.5},
      // Same segments, m reversed: the touch is at m0 now.
      {"collinear overlap reversed", {2, 1, 0}, {0, 2, 0}, {1, 0, 0}, {3, 1, 0}, true, -0.5, 0.0,
       0.5},
      // m (y = 1 + x on [1, 2]) inside n (y = x/2 on [0, 3]): gap -1.5 at x = 1, -2 at x = 2.
      // Touch at m0 (s = 0) over x = 1 of n (t = 1/3).
      {"collinear contained", {1, 2, 0}, {2, 3, 0}, {0, 0, 0}, {3, 1.5, 0}, true, -1.5, 0.0,
       1.0 / 3.0},
      // Collinear on the diagonal x = z. m at y = 2 over x in [0, 1]; n: y = 1 + (x - 0.5)/3 over
      // [0.5, 2]. Overlap [0.5, 1]: gap -1 at x = 0.5, 7/6 - 2 = -5/6 at x = 1 (s = 1, t = 1/3).
      {"collinear diagonal", {0, 2, 0}, {1, 2, 1}, {0.5, 1, 0.5}, {2, 1.5, 2}, true, -5.0 / 6.0,
       1.0, 1.0 / 3.0},
      {"collinear disjoint", {0, 2, 0}, {1, 2, 0}, {2, 0, 0}, {3, 0, 0}, false},
      // End to end at x = 1: one touching point, y_n = 0.5, y_m = 2.
      {"collinear end to end", {0, 2, 0}, {1, 2, 0}, {1, 0.5, 0}, {2, 0, 0}, true, -1.5, 1.0, 0.0},
      // Both horizontal: the gap is -1.5 everywhere on the overlap, so (s, t) is not unique.
      {"collinear constant gap", {0, 2, 0}, {2, 2, 0}, {1, 0.5, 0}, {3, 0.5, 0}, true, -1.5},
      // Vertical moving segment over (0.5, 0.25), the middle of a horizontal fixed one at y = 1.
      // It lands with its lowest end m1 (y = 2, s = 1).
      {"vertical over horizontal", {0.5, 3, 0.25}, {0.5, 2, 0.25}, {0, 1, 0}, {1, 1, 0.5}, true,
       -1.0, 1.0, 0.5},
      {"vertical over horizontal, low end first", {0.5, 2, 0.25}, {0.5, 3, 0.25}, {0, 1, 0},
       {1, 1, 0.5}, true, -1.0, 0.0, 0.5},
      {"vertical beside horizontal", {0.5, 3, 0.3}, {0.5, 2, 0.3}, {0, 1, 0}, {1, 1, 0.5}, false},
      // Horizontal moving segment over a vertical fixed one: met at its top (y = 1, t = 1).
      {"horizontal over vertical", {0, 4, 0}, {1, 4, 1}, {0.5, 0, 0.5}, {0.5, 1, 0.5}, true, -3.0,
       0.5, 1.0},
      // Both vertical at (0.3, 0.7): lowest moving end y = 4 (m1), highest fixed end y = 2 (n1).
      {"both vertical", {0.3, 5, 0.7}, {0.3, 4, 0.7}, {0.3, 1, 0.7}, {0.3, 2, 0.7}, true, -2.0,
       1.0, 1.0},
      {"both vertical apart", {0.3, 5, 0.7}, {0.3, 4, 0.7}, {0.31, 1, 0.7}, {0.31, 2, 0.7}, false},
      // Zero-length moving segment over (0.5, 0.25): t = 0.5 on n, y_n = 0.5.
      {"zero-length moving", {0.5, 3, 0.25}, {0.5, 3, 0.25}, {0, 0, 0}, {1, 1, 0.5}, true, -2.5,
       {}, 0.5},
      {"zero-length moving beside", {0.5, 3, 0.3}, {0.5, 3, 0.3}, {0, 0, 0}, {1, 1, 0.5}, false},
      // Zero-length fixed segment under the middle of m: y_m = 3.5.
      {"zero-length fixed", {0, 3, 0}, {1, 4, 1}, {0.5, 1, 0.5}, {0.5, 1, 0.5}, true, -2.5, 0.5,
       {}},
      {"zero-length both", {0.5, 3, 0.5}, {0.5, 3, 0.5}, {0.5, 1, 0.5}, {0.5, 1, 0.5}, true, -2.0},
      {"zero-length both apart", {0.5, 3, 0.5}, {0.5, 3, 0.5}, {0.5, 1, 0.6}, {0.5, 1, 0.6}, false},
  };
}

void run_edge_edge_cases(Transform tf, double tol_shift, double tol_param) {
  for (const EdgeEdgeCase& c : edge_edge_cases()) {
    SCOPED_TRACE(std::string(c.name) + " (scale " + describe(tf.scale) + ", offset " +
                 describe(tf.offset) + ")");
    const Vec3 m0 = tf(c.m0), m1 = tf(c.m1), n0 = tf(c.n0), n1 = tf(c.n1);
    const auto k = vertical_edge_edge(m0, m1, n0, n1);
    EXPECT_FALSE(std::isnan(k.shift) || std::isnan(k.s) || std::isnan(k.t));
    ASSERT_EQ(is_hit(k.shift), c.hit) << "shift " << describe(k.shift);
    const s3d::kern::SegmentSoA soa{&n0.x, &n0.y, &n0.z, &n1.x, &n1.y, &n1.z};
    double out = 0.0;
    s3d::kern::vertical_edge_edge_batch(m0, m1, soa, 1, &out);
    EXPECT_TRUE(same_bits(out, k.shift)) << describe(out) << " vs " << describe(k.shift);
    if (!c.hit) {
      EXPECT_TRUE(same_bits(k.shift, kNoShift));
      continue;
    }
    EXPECT_NEAR(k.shift, c.shift * tf.scale, tol_shift);
    if (c.s) {
      EXPECT_NEAR(k.s, *c.s, tol_param);
    }
    if (c.t) {
      EXPECT_NEAR(k.t, *c.t, tol_param);
    }
    // Whatever (s, t) is reported must be a real contact: lifted m(s) meets n(t).
    const double tol_point = tol_shift + tol_param * 4.0 * tf.scale;
    EXPECT_NEAR(m0.x + k.s * (m1.x - m0.x), n0.x + k.t * (n1.x - n0.x), tol_point);
    EXPECT_NEAR(m0.y + k.s * (m1.y - m0.y) + k.shift, n0.y + k.t * (n1.y - n0.y), tol_point);
    EXPECT_NEAR(m0.z + k.s * (m1.z - m0.z), n0.z + k.t * (n1.z - n0.z), tol_point);
  }
}

TEST(VerticalEdgeEdge, HandBuiltCases) { run_edge_edge_cases({}, 1e-15, 1e-15); }

TEST(VerticalEdgeEdge, HandBuiltCasesFarFromOrigin) {
  run_edge_edge_cases({1.0, 1e3}, kAgreeRel * 1e3, 1e-9);
}

TEST(VerticalEdgeEdge, HandBuiltCasesAtGrainScales) {
  run_edge_edge_cases({0.002, 0.0}, 1e-12 * 0.002, 1e-9);
  run_edge_edge_cases({2.0, 0.0}, 1e-12 * 2.0, 1e-9);
}

// Same idea for edges: a moving segment passing (up to rounding) through the projection of the
// joint b of a fixed polyline a-b-c must touch both a-b and b-c, at b's height; and one that ends
// exactly above b (s = 0) must too.
TEST(VerticalEdgeEdge, SharedJointHitsBothEdges) {
  Rng rng(0x5ba4ee9ULL);
  long through_cases = 0, ending_cases = 0, failures = 0;
  for (int i = 0; i < 20000; ++i) {
    const Vec3 a = random_in_box(rng), b = random_in_box(rng), c = random_in_box(rng);
    const double angle = rng.uniform(0.0, 6.283185307179586);
    const double vx = 0.5 * std::cos(angle), vz = 0.5 * std::sin(angle);
    // Keep the crossings well conditioned: m's direction clearly apart from both fixed edges.
    auto sine_to = [&](Vec3 p0, Vec3 p1) {
      const double ex = p1.x - p0.x, ez = p1.z - p0.z, len = std::sqrt(ex * ex + ez * ez);
      return len < 0.1 ? 0.0 : std::fabs(ex * vz - ez * vx) / (0.5 * len);
    };
    if (sine_to(a, b) < 0.1 || sine_to(b, c) < 0.1) continue;
    const bool ending = rng.uniform01() < 0.3;
    Vec3 m0, m1;
    if (ending) {
      m0 = {b.x, 2.0 + rng.uniform01(), b.z};
      m1 = {b.x + vx, 2.0 + rng.uniform01(), b.z + vz};
    } else {
      m0 = {b.x - vx, 2.0 + rng.uniform01(), b.z - vz};
      m1 = {b.x + vx, 2.0 + rng.uniform01(), b.z + vz};
    }
    const double y_moving = ending ? m0.y : 0.5 * (m0.y + m1.y);
    const double expected = b.y - y_moving;
    ending ? ++ending_cases : ++through_cases;
    const s3d::kern::VerticalEdgeEdgeHit edges[] = {vertical_edge_edge(m0, m1, a, b),
                                                    vertical_edge_edge(m0, m1, b, c),
                                                    vertical_edge_edge(m1, m0, c, b)};
    for (const auto& k : edges) {
      const bool ok = is_hit(k.shift) && std::fabs(k.shift - expected) <= kAgreeRel * 4.0;
      if (!ok && ++failures <= kMaxReported) {
        ADD_FAILURE() << (ending ? "ending above" : "through") << " joint: shift "
                      << describe(k.shift) << ", expected " << describe(expected)
                      << " for m0=" << describe(m0) << " m1=" << describe(m1)
                      << " a=" << describe(a) << " b=" << describe(b) << " c=" << describe(c);
      }
    }
  }
  std::printf("[ shared   ] edge-edge through-joint cases %ld, ending-at-joint cases %ld\n",
              through_cases, ending_cases);
  EXPECT_EQ(failures, 0);
  EXPECT_GE(through_cases + ending_cases, 5000);
}

// ---------------------------------------------------------------------------------------------
// Batched twins vs scalar forms: bit for bit, degenerate lanes included

struct TriangleColumns {
  std::vector<double> x0, y0, z0, x1, y1, z1, x2, y2, z2;
  void push(Vec3 a, Vec3 b, Vec3 c) {
    x0.push_back(a.x); y0.push_back(a.y); z0.push_back(a.z);
    x1.push_back(b.x); y1.push_back(b.y); z1.push_back(b.z);
    x2.push_back(c.x); y2.push_back(c.y); z2.push_back(c.z);
  }
  s3d::kern::TriangleSoA view() const {
    return {x0.data(), y0.data(), z0.data(), x1.data(), y1.data(), z1.data(),
            x2.data(), y2.data(), z2.data()};
  }
};

// The instruction sets this CPU runs the batched loops on.
std::vector<s3d::kern::Isa> batch_isas() {
  std::vector<s3d::kern::Isa> v;
  for (const s3d::kern::Isa isa : s3d::kern::kAllIsas)
    if (s3d::kern::cpu_has(isa)) v.push_back(isa);
  return v;
}

TEST(VerticalPointTriangle, BatchMatchesScalarBitwise) {
  Rng rng(0xba7c4ULL);
  long lanes = 0, hit_lanes = 0, mismatches = 0;
  for (int batch = 0; batch < 3000; ++batch) {
    const Vec3 p{rng.uniform(0.2, 0.8), rng.uniform(1.0, 2.0), rng.uniform(0.2, 0.8)};
    const int n = rng.below(34);  // includes empty batches
    TriangleColumns cols;
    for (int i = 0; i < n; ++i) {
      Vec3 a = random_in_box(rng), b = random_in_box(rng), c = random_in_box(rng);
      switch (rng.below(7)) {
        case 0:  // vertical face through p's vertical line
          a.z = b.z = c.z = p.z;
          break;
        case 1:  // vertical face in a general direction (collinear projection up to rounding)
          c = {a.x + 0.37 * (b.x - a.x), c.y, a.z + 0.37 * (b.z - a.z)};
          break;
        case 2:  // p's projection on the midpoint of edge b-c
          c = {2.0 * p.x - b.x, c.y, 2.0 * p.z - b.z};
          break;
        case 3:  // p's projection on a corner
          a.x = p.x;
          a.z = p.z;
          break;
        case 4:  // all corners coincide
          b = c = a;
          break;
        case 5:  // sliver
          c = {a.x + 0.5 * (b.x - a.x) + 1e-9, c.y, a.z + 0.5 * (b.z - a.z)};
          break;
        default:
          break;
      }
      cols.push(a, b, c);
    }
    // Each instruction set the batched loop is compiled for (kernels/simd_isa.h).
    for (const s3d::kern::Isa isa : batch_isas()) {
    std::vector<double> out(static_cast<std::size_t>(n) + 1, 12345.0);  // last: overrun guard
    s3d::kern::vertical_point_triangle_batch(p, cols.view(), static_cast<std::size_t>(n),
                                             out.data(), isa);
    EXPECT_EQ(out[n], 12345.0) << "batch wrote past its end";
    for (int i = 0; i < n; ++i) {
      const Vec3 a{cols.x0[i], cols.y0[i], cols.z0[i]}, b{cols.x1[i], cols.y1[i], cols.z1[i]},
          c{cols.x2[i], cols.y2[i], cols.z2[i]};
      const double scalar = vertical_point_triangle(p, a, b, c).shift;
      ++lanes;
      if (is_hit(scalar)) ++hit_lanes;
      if (!same_bits(out[i], scalar) && ++mismatches <= kMaxReported) {
        ADD_FAILURE() << "batch " << describe(out[i]) << " vs scalar " << describe(scalar)
                      << " for p=" << describe(p) << " n0=" << describe(a) << " n1=" << describe(b)
                      << " n2=" << describe(c);
      }
    }
    }
  }
  std::printf("[ batch    ] point-triangle lanes %ld, hit lanes %ld\n", lanes, hit_lanes);
  EXPECT_EQ(mismatches, 0);
  EXPECT_GE(hit_lanes, lanes / 10);
}

struct SegmentColumns {
  std::vector<double> x0, y0, z0, x1, y1, z1;
  void push(Vec3 a, Vec3 b) {
    x0.push_back(a.x); y0.push_back(a.y); z0.push_back(a.z);
    x1.push_back(b.x); y1.push_back(b.y); z1.push_back(b.z);
  }
  s3d::kern::SegmentSoA view() const {
    return {x0.data(), y0.data(), z0.data(), x1.data(), y1.data(), z1.data()};
  }
};

TEST(VerticalEdgeEdge, BatchMatchesScalarBitwise) {
  Rng rng(0xba7ceeULL);
  long lanes = 0, hit_lanes = 0, mismatches = 0;
  for (int batch = 0; batch < 3000; ++batch) {
    Vec3 m0{rng.uniform01(), rng.uniform(1.0, 2.0), rng.uniform01()};
    Vec3 m1{rng.uniform01(), rng.uniform(1.0, 2.0), rng.uniform01()};
    const int moving_kind = rng.below(20);
    if (moving_kind == 0) m1 = {m0.x, m1.y, m0.z};  // vertical moving segment: all lanes parallel
    if (moving_kind == 1) m1 = m0;                   // zero-length moving segment
    const int n = rng.below(34);
    SegmentColumns cols;
    for (int i = 0; i < n; ++i) {
      Vec3 a = random_in_box(rng), b = random_in_box(rng);
      const double u = rng.uniform(-0.5, 1.5), v = rng.uniform(-0.5, 1.5);
      switch (rng.below(8)) {
        case 0:  // parallel to m, laterally offset
          b = {a.x + u * (m1.x - m0.x), b.y, a.z + u * (m1.z - m0.z)};
          break;
        case 1:  // on m's line (collinear up to rounding)
          a = {m0.x + u * (m1.x - m0.x), a.y, m0.z + u * (m1.z - m0.z)};
          b = {m0.x + v * (m1.x - m0.x), b.y, m0.z + v * (m1.z - m0.z)};
          break;
        case 2:  // vertical
          b = {a.x, b.y, a.z};
          break;
        case 3:  // zero length
          b = a;
          break;
        case 4:  // through the middle of m's projection
          b = {m0.x + m1.x - a.x, b.y, m0.z + m1.z - a.z};
          break;
        case 5:  // sharing an end's (x, z) with m
          a = {m0.x, a.y, m0.z};
          break;
        default:
          break;
      }
      cols.push(a, b);
    }
    for (const s3d::kern::Isa isa : batch_isas()) {
    std::vector<double> out(static_cast<std::size_t>(n) + 1, 12345.0);
    s3d::kern::vertical_edge_edge_batch(m0, m1, cols.view(), static_cast<std::size_t>(n),
                                        out.data(), isa);
    EXPECT_EQ(out[n], 12345.0) << "batch wrote past its end";
    for (int i = 0; i < n; ++i) {
      const Vec3 a{cols.x0[i], cols.y0[i], cols.z0[i]}, b{cols.x1[i], cols.y1[i], cols.z1[i]};
      const double scalar = vertical_edge_edge(m0, m1, a, b).shift;
      ++lanes;
      if (is_hit(scalar)) ++hit_lanes;
      if (!same_bits(out[i], scalar) && ++mismatches <= kMaxReported) {
        ADD_FAILURE() << "batch " << describe(out[i]) << " vs scalar " << describe(scalar)
                      << " for m0=" << describe(m0) << " m1=" << describe(m1)
                      << " n0=" << describe(a) << " n1=" << describe(b);
      }
    }
    }
  }
  std::printf("[ batch    ] edge-edge lanes %ld, hit lanes %ld\n", lanes, hit_lanes);
  EXPECT_EQ(mismatches, 0);
  EXPECT_GE(hit_lanes, lanes / 10);
}

}  // namespace

// Tests for the rotation contact kernels (kernels/rotation_contact.h).
//
// Why these tests: every contact the settling engine finds while a grain pivots goes through these
// three closed forms, so a wrong sign, a missed degenerate case or a NaN turns into grains turning
// through each other (or stopping on contacts they only graze). We check them five ways:
//  1. random campaigns (>= 100k cases for point-triangle and for edge-edge, 30k point-plane, 15k
//     fixed point vs moving triangle; both senses, random max_angle with some small ones, grain
//     sizes 0.002 mm .. 2 mm, features at ordinary distances from the axis, 1e3 times their size
//     away from it and 1e-3 times their size from it) against brute-force references that turn
//     the moving feature in small steps and never solve for the angle
//     (tests/reference/brute_force_rotation.h); every case also runs mirrored (y -> -y, opposite
//     sense) and must give the same answer;
//  2. hand-built degenerate inputs whose exact answers are worked out in the comments, each also
//     mirrored and at 2^-9, 2 and (unless it depends on exact data) 0.002 mm;
//  3. a moving point crossing the shared edge (or corner) of two faces, up to rounding, must be
//     stopped by at least one of them;
//  4. contacts that exist now (theta = 0), with rounded data: moving in gives 0, moving away the
//     later crossing;
//  5. the batched twins (kernels/rotation_batch.h) against the scalar kernels, lane by lane and
//     bit for bit, on every random and hand-built case above plus perturbed and near-boundary
//     variants (the batched filter may only skip lanes the scalar kernel misses);
//  6. regression tests for kernel bugs found here (exact grazes reported as hits when
//     intermediates round, both edges in one plane z = const never hit, edge-edge contacts near
//     the axis: missed when they exist now, angle off by more than 1e-9 rad); see their comments.
// Inputs whose decision is legitimately ambiguous (the crossing within 1e-9 of a feature boundary,
// a near-tangent crossing, a crossing within 1e-10 rad of 0 or max_angle, an angle that rounding
// of the inputs alone moves by more than ~1e-10 rad) are excluded from the agreement check,
// counted, and required to be rare (< 0.5%).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "kernels/rotation_batch.h"
#include "kernels/rotation_contact.h"
#include "tests/reference/brute_force_rotation.h"

namespace {

using s3d::kern::kNoAngle;
using s3d::kern::RotationHit;
using s3d::kern::rotation_edge_edge;
using s3d::kern::rotation_point_plane;
using s3d::kern::rotation_point_triangle;
using s3d::kern::Vec3;
namespace rot = s3d::ref::rot;
using Real = rot::Real;

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Agreement with the reference: angle within kAgreeAngle rad; contact point within kAgreeRel of
// the configuration's scale (its largest distance from the origin, the pivot).
constexpr double kAgreeAngle = 1e-9;
constexpr double kAgreeRel = 1e-9;
// Reported parameters may exceed [0, 1] by the kernels' inclusive slack (1e-12) plus rounding.
constexpr double kParamTol = 1e-9;
// Campaign health: enough hits to test something, few exclusions.
constexpr double kMinHitFraction = 0.25;
constexpr double kMinMissFraction = 0.10;
constexpr double kMaxExcludedFraction = 0.005;
constexpr int kMaxReported = 8;
// Rounding the inputs alone (1e-16 relative) moves the true angle by about 1e-16 times the
// reference's conditioning; above this, 1e-9 rad is out of reach of any double evaluation and
// the case is excluded as ill-conditioned.
constexpr double kMaxConditioning = 1e6;

// Uniform doubles from raw 64-bit draws (independent of the standard library's distributions).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  double uniform01() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform01(); }
  double log_uniform(double lo, double hi) { return lo * std::pow(hi / lo, uniform01()); }
  double sign() { return uniform01() < 0.5 ? -1.0 : 1.0; }
  Vec3 unit() {
    for (;;) {
      const Vec3 v{uniform(-1, 1), uniform(-1, 1), uniform(-1, 1)};
      const double n2 = s3d::kern::norm2(v);
      if (n2 > 1e-4 && n2 <= 1.0) return (1.0 / std::sqrt(n2)) * v;
    }
  }

 private:
  std::mt19937_64 engine_;
};

// Test-side geometry (double; the reference has its own in long double).
Vec3 turn(Vec3 p, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {c * p.x - s * p.y, s * p.x + c * p.y, p.z};
}
Vec3 mirror(Vec3 v) { return {v.x, -v.y, v.z}; }
Vec3 velocity(Vec3 x, double sense) { return {-sense * x.y, sense * x.x, 0.0}; }
Vec3 unit(Vec3 v) { return s3d::kern::normalized(v); }

std::string describe(Vec3 v) {
  char buf[112];
  std::snprintf(buf, sizeof buf, "{%.17g, %.17g, %.17g}", v.x, v.y, v.z);
  return buf;
}
std::string describe(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

bool is_hit(const RotationHit& h) { return h.angle != kNoAngle; }
bool has_nan(const RotationHit& h) {
  return std::isnan(h.angle) || std::isnan(h.point.x) || std::isnan(h.point.y) ||
         std::isnan(h.point.z) || std::isnan(h.s) || std::isnan(h.t);
}

// |a - b| in long double.
Real distance(rot::RVec a, rot::RVec b) { return rot::length(a - b); }
rot::RVec wide(Vec3 v) { return rot::widen(v); }
// p turned by sense * angle, in long double.
rot::RVec turned_wide(Vec3 p, double sense, double angle) {
  return rot::turned(wide(p), std::cos(Real(angle)), Real(sense) * std::sin(Real(angle)));
}

double scale_of(std::initializer_list<Vec3> points) {
  double s = 0.0;
  for (const Vec3& v : points) s = std::max(s, s3d::kern::norm(v));
  return s;
}

// Random max_angle in (0, 2 pi]: mostly uniform, some small (down to 1e-6 rad), some a full turn.
double random_max_angle(Rng& rng) {
  const double u = rng.uniform01();
  if (u < 0.6) return kTwoPi * (1.0 - rng.uniform01());
  if (u < 0.85) return rng.log_uniform(1e-6, 1e-1);
  return kTwoPi;
}

// Distances from the axis relative to the feature size: ordinary, far (1e3), near (1e-3).
enum class Reach { kOrdinary, kFar, kNear };
Reach random_reach(Rng& rng) {
  const double u = rng.uniform01();
  return u < 0.6 ? Reach::kOrdinary : u < 0.8 ? Reach::kFar : Reach::kNear;
}
double radius_for(Rng& rng, Reach reach, double size) {
  switch (reach) {
    case Reach::kFar: return size * 1e3 * rng.uniform(0.5, 2.0);
    case Reach::kNear: return size * 1e-3 * rng.uniform(0.5, 2.0);
    default: return size * rng.uniform(0.3, 3.0);
  }
}
const char* reach_name(Reach r) {
  return r == Reach::kFar ? "far from" : r == Reach::kNear ? "near" : "ordinary distance from";
}

struct CampaignStats {
  long cases = 0, hits = 0, misses = 0, excluded = 0, failures = 0;
  long mirror_checked = 0;
  std::map<std::string, long> excluded_by_reason;
  std::map<std::string, long> hits_by_family;
  std::map<std::string, long> cases_by_reach, hits_by_reach;  // ordinary / far / near the axis
  void count(const std::string& family, bool hit) {
    const std::size_t slash = family.find('/');
    const std::string reach = slash == std::string::npos ? "" : family.substr(slash + 1);
    ++cases_by_reach[reach];
    if (!hit) return;
    ++hits_by_family[family.substr(0, slash)];
    ++hits_by_reach[reach];
  }
};

void report(const char* name, const CampaignStats& st) {
  std::printf(
      "[ campaign ] %-28s cases %7ld  hits %7ld  misses %7ld  excluded %4ld  failures %ld\n", name,
      st.cases, st.hits, st.misses, st.excluded, st.failures);

  for (const auto& [why, n] : st.excluded_by_reason)
    std::printf("[ campaign ]   excluded: %-36s %ld\n", why.c_str(), n);
  std::string fam;
  for (const auto& [f, n] : st.hits_by_family) fam += " " + f + "=" + std::to_string(n);
  if (!fam.empty()) std::printf("[ campaign ]   hits by family:%s\n", fam.c_str());
  std::string reach;
  for (const auto& [r, n] : st.cases_by_reach)
    reach += " " + r + "=" +
             std::to_string(st.hits_by_reach.count(r) ? st.hits_by_reach.at(r) : 0) + "/" +
             std::to_string(n);
  if (!reach.empty())
    std::printf("[ campaign ]   hits/cases by distance from the axis:%s\n", reach.c_str());
}

void expect_healthy(const CampaignStats& st) {
  EXPECT_EQ(st.failures, 0);
  EXPECT_GE(st.hits, static_cast<long>(kMinHitFraction * st.cases)) << "too few hits";
  EXPECT_GE(st.misses, static_cast<long>(kMinMissFraction * st.cases)) << "too few misses";
  EXPECT_LE(st.excluded, static_cast<long>(kMaxExcludedFraction * st.cases))
      << "too many exclusions";
  // Features far from the axis and near it must really be exercised, with hits.
  for (const auto& [r, n] : st.cases_by_reach) {
    const long h = st.hits_by_reach.count(r) ? st.hits_by_reach.at(r) : 0;
    EXPECT_GE(h, static_cast<long>(0.2 * n)) << "too few hits " << r << " the axis";
    EXPECT_GE(n, st.cases / 10) << "too few cases " << r << " the axis";
  }
}

// Whether a reference answer must be left out of the agreement check, and why.
template <class Ref>
const char* exclusion(const Ref& r) {
  if (r.event.degenerate) return "degenerate (identically zero)";
  if (r.event.ambiguous) return r.event.reason;
  if (r.event.hit && r.conditioning > kMaxConditioning) return "ill-conditioned";
  return nullptr;
}

// One comparison of a kernel answer with the reference's. Returns false (and reports) on failure.
struct Verdict {
  bool ok = true;
  std::string what;
};

Verdict compare_angle(const RotationHit& k, bool ref_hit, Real ref_angle) {
  Verdict v;
  if (has_nan(k)) return {false, "NaN in the kernel's result"};
  if (is_hit(k) != ref_hit) {
    return {false, std::string("hit/miss disagreement: kernel ") +
                       (is_hit(k) ? "hit at " + describe(k.angle) : std::string("miss")) +
                       ", reference " +
                       (ref_hit ? "hit at " + describe(static_cast<double>(ref_angle))
                                : std::string("miss"))};
  }
  if (ref_hit && !(std::fabs(k.angle - static_cast<double>(ref_angle)) <= kAgreeAngle)) {
    return {false, "angle " + describe(k.angle) + " vs reference " +
                       describe(static_cast<double>(ref_angle))};
  }
  return v;
}

// ---------------------------------------------------------------------------------------------
// Point - triangle: random campaign

struct PointTriangleInput {
  Vec3 p, n0, n1, n2;
  double sense = 1.0, max_angle = kTwoPi;
  std::string family;
};

PointTriangleInput random_point_triangle(Rng& rng) {
  PointTriangleInput in;
  const double size = rng.log_uniform(0.002, 2.0);
  const Reach reach = random_reach(rng);
  in.sense = rng.sign();
  in.max_angle = random_max_angle(rng);
  const double rp = radius_for(rng, reach, size);
  const double phi = rng.uniform(-kPi, kPi);
  in.p = {rp * std::cos(phi), rp * std::sin(phi), size * rng.uniform(-1.0, 1.0)};
  const double target = in.max_angle * rng.uniform(0.0, 1.15);
  const Vec3 q = turn(in.p, in.sense * target);  // where the point will be at `target`
  const Vec3 v = velocity(q, in.sense);

  const double kind = rng.uniform01();
  if (kind < 0.12) {
    // Unconstrained: corners scattered around q, the plane need not pass through it.
    in.family = std::string("free/") + reach_name(reach);
    in.n0 = q + size * rng.unit();
    in.n1 = q + size * rng.unit();
    in.n2 = q + size * rng.unit();
    return in;
  }
  // A plane through q, crossed at `target` moving in (80%) or out.
  Vec3 n;
  bool horizontal_edge = false;
  if (kind < 0.22) {
    // Nearly perpendicular to the axis (|N_xy| / |N| from 1e-4 to 1e-2): the circle-plane
    // coefficients nearly vanish.
    // Near the axis the circle is 1e-3 of the triangle: tilts below 1e-2 would make the angle
    // ill-conditioned (rounding the corners moves it by more than 1e-10 rad), so tilt more.
    const double tilt = reach == Reach::kNear ? rng.log_uniform(1e-2, 1e-1)
                                              : rng.log_uniform(1e-4, 1e-2);
    const double a = rng.uniform(-kPi, kPi);
    n = unit(Vec3{tilt * std::cos(a), tilt * std::sin(a), rng.sign()});
    in.family = std::string("flat-plane/") + reach_name(reach);
  } else if (kind < 0.40) {
    n = rng.unit();
    horizontal_edge = true;  // edge n0-n2 parallel to the xy plane: n20z = 0 exactly
    in.family = std::string("n20z=0/") + reach_name(reach);
  } else {
    n = rng.unit();
    in.family = std::string("generic/") + reach_name(reach);
  }
  const bool entering = rng.uniform01() < 0.8;
  if ((s3d::kern::dot(v, n) < 0.0) != entering) n = -n;
  // In-plane basis (e1, e2, n right-handed); e1 horizontal when an edge must be.
  Vec3 e1 = horizontal_edge ? unit(s3d::kern::cross(Vec3{0, 0, 1}, n))
                            : unit(s3d::kern::cross(n, rng.unit()));
  if (horizontal_edge && !(s3d::kern::norm(e1) > 0.5)) e1 = {1, 0, 0};
  const Vec3 e2 = s3d::kern::cross(n, e1);
  double cx[3], cy[3];
  for (;;) {
    for (int i = 0; i < 3; ++i) {
      cx[i] = size * rng.uniform(-1.0, 1.0);
      cy[i] = size * rng.uniform(-1.0, 1.0);
    }
    if (horizontal_edge) cy[2] = cy[0];
    const double area2 = (cx[1] - cx[0]) * (cy[2] - cy[0]) - (cy[1] - cy[0]) * (cx[2] - cx[0]);
    if (std::fabs(area2) < 0.1 * size * size) continue;
    if (area2 < 0.0) {  // clockwise in (e1, e2): flip e1's sign instead of reordering corners
      for (int i = 0; i < 3; ++i) cx[i] = -cx[i];
    }
    break;
  }
  // Where q falls in the triangle: inside (70%) or around it.
  double l1, l2;
  if (rng.uniform01() < 0.7) {
    l1 = rng.uniform01();
    l2 = rng.uniform01();
    if (l1 + l2 > 1.0) {
      l1 = 1.0 - l1;
      l2 = 1.0 - l2;
    }
  } else {
    l1 = rng.uniform(-0.3, 1.3);
    l2 = rng.uniform(-0.3, 1.3);
  }
  const double l0 = 1.0 - l1 - l2;
  const double qx = l0 * cx[0] + l1 * cx[1] + l2 * cx[2], qy = l0 * cy[0] + l1 * cy[1] + l2 * cy[2];
  Vec3 corner[3];
  for (int i = 0; i < 3; ++i) corner[i] = q + (cx[i] - qx) * e1 + (cy[i] - qy) * e2;
  in.n0 = corner[0];
  in.n1 = corner[1];
  in.n2 = corner[2];
  return in;
}

void check_point_triangle_case(const PointTriangleInput& in, CampaignStats& st) {
  ++st.cases;
  const RotationHit k = rotation_point_triangle(in.p, in.n0, in.n1, in.n2, in.sense, in.max_angle);
  const auto r = rot::brute_force_point_triangle(in.p, in.n0, in.n1, in.n2, in.sense, in.max_angle);
  const double scale = scale_of({in.p, in.n0, in.n1, in.n2});
  auto where = [&] {
    return "[" + in.family + "] p=" + describe(in.p) + " n0=" + describe(in.n0) +
           " n1=" + describe(in.n1) + " n2=" + describe(in.n2) + " sense=" + describe(in.sense) +
           " max_angle=" + describe(in.max_angle);
  };
  auto fail = [&](const std::string& what) {
    if (++st.failures <= kMaxReported) ADD_FAILURE() << what << "\n  input: " << where();
  };
  if (has_nan(k)) fail("NaN in the kernel's result");
  if (const char* why = exclusion(r)) {
    ++st.excluded;
    ++st.excluded_by_reason[why];
    return;
  }
  const Verdict v = compare_angle(k, r.event.hit, r.event.angle);
  if (!v.ok) return fail(v.what);
  is_hit(k) ? ++st.hits : ++st.misses;
  st.count(in.family, is_hit(k));
  if (is_hit(k)) {
    // The contact point is the turned point, and (s, t) name it on the triangle.
    const Real tol = kAgreeRel * scale;
    const rot::RVec at = turned_wide(in.p, in.sense, k.angle);
    if (distance(at, wide(k.point)) > tol) fail("contact point is not the turned point");
    const rot::RVec from_st = wide(in.n0) + Real(k.s) * (wide(in.n1) - wide(in.n0)) +
                              Real(k.t) * (wide(in.n2) - wide(in.n0));
    if (distance(from_st, wide(k.point)) > tol)
      fail("(s, t) = (" + describe(k.s) + ", " + describe(k.t) + ") do not name the contact point");
    if (k.s < -kParamTol || k.t < -kParamTol || k.s + k.t > 1.0 + kParamTol)
      fail("barycentrics out of range: " + describe(k.s) + ", " + describe(k.t));
  }
  // Mirror y -> -y: the triangle keeps its outward side with two corners swapped, the sense flips.
  const RotationHit km = rotation_point_triangle(mirror(in.p), mirror(in.n0), mirror(in.n2),
                                                 mirror(in.n1), -in.sense, in.max_angle);
  ++st.mirror_checked;
  const Verdict vm = compare_angle(km, r.event.hit, r.event.angle);
  if (!vm.ok) return fail("mirrored input: " + vm.what);
  if (is_hit(km) && distance(wide(km.point), wide(mirror(k.point))) > kAgreeRel * scale)
    fail("mirrored contact point " + describe(km.point) + " vs " + describe(mirror(k.point)));
}

TEST(RotationPointTriangle, RandomAgainstBruteForce) {
  Rng rng(0x9017a7e5ULL);
  CampaignStats st;
  for (int i = 0; i < 100000; ++i) check_point_triangle_case(random_point_triangle(rng), st);
  report("point-triangle", st);
  expect_healthy(st);
  EXPECT_EQ(st.mirror_checked + st.failures, st.cases - st.excluded);
}

// A fixed point against a turning triangle is documented as the same call with -sense. The
// reference here turns the triangle's corners (not the point), so it checks that rule.
TEST(RotationPointTriangle, FixedPointAgainstMovingTriangle) {
  Rng rng(0xf1bed9ULL);
  CampaignStats st;
  for (int i = 0; i < 15000; ++i) {
    // in.p is the fixed point now; in.sense is its motion relative to the triangle (the sampler
    // places the triangle on that path), so the triangle itself turns the other way.
    const PointTriangleInput in = random_point_triangle(rng);
    const double triangle_sense = -in.sense;
    ++st.cases;
    const RotationHit k =
        rotation_point_triangle(in.p, in.n0, in.n1, in.n2, -triangle_sense, in.max_angle);
    const auto r = rot::brute_force_fixed_point_moving_triangle(in.p, in.n0, in.n1, in.n2,
                                                                triangle_sense, in.max_angle);
    auto where = [&] {
      return "[" + in.family + "] q=" + describe(in.p) + " n0=" + describe(in.n0) +
             " n1=" + describe(in.n1) + " n2=" + describe(in.n2) +
             " triangle sense=" + describe(triangle_sense) + " max_angle=" + describe(in.max_angle);
    };
    if (const char* why = exclusion(r)) {
      ++st.excluded;
      ++st.excluded_by_reason[why];
      continue;
    }
    const Verdict v = compare_angle(k, r.event.hit, r.event.angle);
    if (!v.ok) {
      if (++st.failures <= kMaxReported) ADD_FAILURE() << v.what << "\n  input: " << where();
      continue;
    }
    is_hit(k) ? ++st.hits : ++st.misses;
    st.count(in.family, is_hit(k));
    // The kernel's point is the fixed point seen from the triangle's unturned frame.
    if (is_hit(k) && distance(wide(k.point), r.point) > kAgreeRel * scale_of({in.p, in.n0})) {
      if (++st.failures <= kMaxReported)
        ADD_FAILURE() << "contact point " << describe(k.point) << "\n  input: " << where();
    }
  }
  report("fixed point, moving triangle", st);
  expect_healthy(st);
}

// ---------------------------------------------------------------------------------------------
// Point - plane: random campaign

TEST(RotationPointPlane, RandomAgainstBruteForce) {
  Rng rng(0x91a7eULL);
  CampaignStats st;
  for (int i = 0; i < 30000; ++i) {
    const double size = rng.log_uniform(0.002, 2.0);
    const Reach reach = random_reach(rng);
    const double sense = rng.sign(), max_angle = random_max_angle(rng);
    const double rp = radius_for(rng, reach, size), phi = rng.uniform(-kPi, kPi);
    const Vec3 p{rp * std::cos(phi), rp * std::sin(phi), size * rng.uniform(-1.0, 1.0)};
    const Vec3 q = turn(p, sense * max_angle * rng.uniform(0.0, 1.15));
    // 10% nearly perpendicular to the axis (less so near it, where the circle is tiny and a
    // smaller tilt would make the angle ill-conditioned).
    const double tilt = reach == Reach::kNear ? 3e-2 : 1e-3;
    Vec3 n = rng.uniform01() < 0.1 ? Vec3{tilt * rng.uniform(-1, 1), tilt * rng.uniform(-1, 1), 1}
                                   : rng.unit();
    if ((s3d::kern::dot(velocity(q, sense), n) < 0.0) != (rng.uniform01() < 0.8)) n = -n;
    n = rng.log_uniform(0.01, 100.0) * n;  // N need not be unit
    const Vec3 through = rng.uniform01() < 0.9 ? q : q + size * rng.unit();
    const double c = s3d::kern::dot(n, through);
    ++st.cases;
    const RotationHit k = rotation_point_plane(p, n, c, sense, max_angle);
    const auto r = rot::brute_force_point_plane(p, n, c, sense, max_angle);
    auto where = [&] {
      return "[" + std::string(reach_name(reach)) + "] p=" + describe(p) + " N=" + describe(n) +
             " c=" + describe(c) + " sense=" + describe(sense) +
             " max_angle=" + describe(max_angle);
    };
    auto fail = [&](const std::string& what) {
      if (++st.failures <= kMaxReported) ADD_FAILURE() << what << "\n  input: " << where();
    };
    if (has_nan(k)) fail("NaN in the kernel's result");
    if (const char* why = exclusion(r)) {
      ++st.excluded;
      ++st.excluded_by_reason[why];
      continue;
    }
    const Verdict v = compare_angle(k, r.event.hit, r.event.angle);
    if (!v.ok) {
      fail(v.what);
      continue;
    }
    is_hit(k) ? ++st.hits : ++st.misses;
    st.count(std::string("plane/") + reach_name(reach), is_hit(k));
    if (is_hit(k)) {
      const double scale = std::max(s3d::kern::norm(p), std::fabs(c) / s3d::kern::norm(n));
      const Real tol = kAgreeRel * scale;
      if (distance(turned_wide(p, sense, k.angle), wide(k.point)) > tol)
        fail("contact point is not the turned point");
      const Real off = (rot::dot(wide(n), wide(k.point)) - c) / rot::length(wide(n));
      if (std::fabs(off) > tol) fail("contact point is off the plane by " + describe(double(off)));
    }
    const RotationHit km = rotation_point_plane(mirror(p), mirror(n), c, -sense, max_angle);
    const Verdict vm = compare_angle(km, r.event.hit, r.event.angle);
    if (!vm.ok) fail("mirrored input: " + vm.what);
  }
  report("point-plane", st);
  expect_healthy(st);
}

// ---------------------------------------------------------------------------------------------
// Edge - edge: random campaign

struct EdgeEdgeInput {
  Vec3 m0, m1, n0, n1, bn;
  double sense = 1.0, max_angle = kTwoPi;
  std::string family;
};

EdgeEdgeInput random_edge_edge(Rng& rng) {
  EdgeEdgeInput in;
  const double size = rng.log_uniform(0.002, 2.0);
  const Reach reach = random_reach(rng);
  in.sense = rng.sign();
  in.max_angle = random_max_angle(rng);
  const double rm = radius_for(rng, reach, size), phi = rng.uniform(-kPi, kPi);
  in.m0 = {rm * std::cos(phi), rm * std::sin(phi), size * rng.uniform(-1.0, 1.0)};
  const double lm = size * rng.uniform(0.3, 1.0), ln = size * rng.uniform(0.3, 1.0);
  Vec3 m10 = lm * rng.unit(), n10 = ln * rng.unit();
  const double kind = rng.uniform01();
  std::string fam;
  if (kind < 0.10) {
    fam = "fixed-flat";  // n10z = 0 exactly
    const double a = rng.uniform(-kPi, kPi);
    n10 = {ln * std::cos(a), ln * std::sin(a), 0.0};
  } else if (kind < 0.20) {
    fam = "moving-flat";  // m10z = 0 exactly
    const double a = rng.uniform(-kPi, kPi);
    m10 = {lm * std::cos(a), lm * std::sin(a), 0.0};
  } else if (kind < 0.25) {
    fam = "moving-vertical";
    m10 = {0.0, 0.0, rng.sign() * lm};
  } else if (kind < 0.30) {
    fam = "fixed-vertical";
    n10 = {0.0, 0.0, rng.sign() * ln};
  } else if (kind < 0.40) {
    // Same slope (|Q| = |S|: the quadratic's leading coefficient vanishes); a third parallel.
    fam = "equal-slope";
    const double a = rng.uniform01() < 0.33 ? 0.0 : rng.uniform(-kPi, kPi);
    n10 = (ln / lm) * turn(m10, a);
    if (rng.uniform01() < 0.5) n10 = -n10;
  } else if (kind < 0.45) {
    // Both nearly flat (z slopes 1e-6 .. 1e-2): the z constraint couples s and t steeply.
    fam = "both-nearly-flat";
    const double a1 = rng.uniform(-kPi, kPi), a2 = rng.uniform(-kPi, kPi);
    const double z1 = rng.sign() * rng.log_uniform(1e-6, 1e-2);
    const double z2 = rng.sign() * rng.log_uniform(1e-6, 1e-2);
    m10 = lm * unit(Vec3{std::cos(a1), std::sin(a1), z1});
    n10 = ln * unit(Vec3{std::cos(a2), std::sin(a2), z2});
  } else if (kind < 0.50) {
    fam = "free";
  } else {
    fam = "generic";
  }
  in.family = fam + "/" + reach_name(reach);
  in.m1 = in.m0 + m10;
  if (fam == "free") {
    // Unconstrained: the fixed segment near the moving one's circle at a random angle.
    const Vec3 c = turn(in.m0 + rng.uniform01() * m10, rng.uniform(-kPi, kPi));
    in.n0 = c + size * rng.unit();
    in.n1 = in.n0 + n10;
    in.bn = rng.unit();
    return in;
  }
  // The moving point at parameter s* reaches c at `target`; the fixed segment passes c at t*.
  const double s_star = rng.uniform(-0.1, 1.1), t_star = rng.uniform(-0.1, 1.1);
  const double target = in.max_angle * rng.uniform(0.0, 1.15);
  const Vec3 c = turn(in.m0 + s_star * m10, in.sense * target);
  in.n0 = c - t_star * n10;
  in.n1 = in.n0 + n10;
  // bn: the contact normal at c on the side that makes this crossing an approach (80%), tilted.
  const Vec3 d = s3d::kern::cross(turn(m10, in.sense * target), n10);
  Vec3 enter = s3d::kern::dot(velocity(c, in.sense), d) < 0.0 ? d : -d;
  if (rng.uniform01() < 0.2) enter = -enter;
  in.bn = unit(enter) + 0.6 * rng.unit();
  return in;
}

// Near the axis the expanded quadratic's discriminant qb^2 - qa qc cancels terms of size
// |S|^2 |R|^2 (R the fixed line's point at the moving segment's base height, far from the axis)
// down to |S|^2 (rho^2 - delta^2); the kernel polishes its roots with Newton steps on the
// unexpanded equation. This test found the loss (angles off by up to 2.5e-7 rad at 1e-4 of the
// length from the axis) before the polish; no deviation is tolerated now.
Verdict edge_edge_verdict(const RotationHit& k, const rot::EdgeContactRef& r, double, CampaignStats&) {
  return compare_angle(k, r.event.hit, r.event.angle);
}

void check_edge_edge_case(const EdgeEdgeInput& in, CampaignStats& st) {
  ++st.cases;
  const RotationHit k =
      rotation_edge_edge(in.m0, in.m1, in.n0, in.n1, in.bn, in.sense, in.max_angle);
  const auto r =
      rot::brute_force_edge_edge(in.m0, in.m1, in.n0, in.n1, in.bn, in.sense, in.max_angle);
  const double scale = scale_of({in.m0, in.m1, in.n0, in.n1});
  auto where = [&] {
    return "[" + in.family + "] m0=" + describe(in.m0) + " m1=" + describe(in.m1) +
           " n0=" + describe(in.n0) + " n1=" + describe(in.n1) + " bn=" + describe(in.bn) +
           " sense=" + describe(in.sense) + " max_angle=" + describe(in.max_angle);
  };
  auto fail = [&](const std::string& what) {
    if (++st.failures <= kMaxReported) ADD_FAILURE() << what << "\n  input: " << where();
  };
  if (has_nan(k)) fail("NaN in the kernel's result");
  if (const char* why = exclusion(r)) {
    ++st.excluded;
    ++st.excluded_by_reason[why];
    return;
  }
  const Verdict v = edge_edge_verdict(k, r, scale, st);
  if (!v.ok) return fail(v.what);
  is_hit(k) ? ++st.hits : ++st.misses;
  st.count(in.family, is_hit(k));
  if (is_hit(k)) {
    // The contact point is n(t) on the fixed segment and the turned m(s) on the moving one.
    const Real tol = kAgreeRel * scale;
    const rot::RVec on_n = wide(in.n0) + Real(k.t) * (wide(in.n1) - wide(in.n0));
    const rot::RVec m_s = wide(in.m0) + Real(k.s) * (wide(in.m1) - wide(in.m0));
    const rot::RVec on_m =
        rot::turned(m_s, std::cos(Real(k.angle)), Real(in.sense) * std::sin(Real(k.angle)));
    if (distance(on_n, wide(k.point)) > tol)
      fail("contact point is not n(t), t = " + describe(k.t));
    if (distance(on_m, wide(k.point)) > tol)
      fail("contact point is not the turned m(s), s = " + describe(k.s));
    if (k.s < -kParamTol || k.s > 1 + kParamTol || k.t < -kParamTol || k.t > 1 + kParamTol)
      fail("parameters out of range: " + describe(k.s) + ", " + describe(k.t));
  }
  const RotationHit km = rotation_edge_edge(mirror(in.m0), mirror(in.m1), mirror(in.n0),
                                            mirror(in.n1), mirror(in.bn), -in.sense, in.max_angle);
  ++st.mirror_checked;
  const Verdict vm = edge_edge_verdict(km, r, scale, st);
  if (!vm.ok) return fail("mirrored input: " + vm.what);
  if (is_hit(km) && distance(wide(km.point), wide(mirror(k.point))) > kAgreeRel * scale)
    fail("mirrored contact point " + describe(km.point) + " vs " + describe(mirror(k.point)));
}

TEST(RotationEdgeEdge, RandomAgainstBruteForce) {
  Rng rng(0xed9e7a7eULL);
  CampaignStats st;
  for (int i = 0; i < 100000; ++i) check_edge_edge_case(random_edge_edge(rng), st);
  report("edge-edge", st);
  expect_healthy(st);
  EXPECT_EQ(st.mirror_checked + st.failures, st.cases - st.excluded);
}


// ---------------------------------------------------------------------------------------------
// Hand-built cases with exact answers
//
// Most cases use the 3-4-5 triangle: the point (5, 0, z) turned by +A43 = atan2(4, 3) (cosine
// 3/5, sine 4/5) lands on (3, 4, z), turned by -A43 on (3, -4, z). The plane x = 3 meets the
// circle of radius 5 exactly there. Cases near tangency use x_n = 1 - 2^-47, the cosine of
// alpha = 2 asin(2^-24) (about 1.19e-7 rad): 1 - cos(alpha) = 2 sin^2(alpha / 2) = 2^-47 exactly.
// Every case also runs mirrored (y -> -y, opposite sense, triangle corners n1 and n2 swapped),
// which must give the same angle, and at 2^-9 mm (dyadic, so the data stay exact) and 2 mm;
// cases that do not depend on exact data also at 0.002 mm.

const double kA43 = std::atan2(4.0, 3.0);
const double kXn = 1.0 - 0x1p-47;
const double kAlpha = static_cast<double>(2.0L * std::asin(0x1p-24L));
const double kSinAlpha = std::sin(kAlpha);

// Tolerances for exact data: the kernels' answers are a few roundings away from exact.
constexpr double kExactAngle = 1e-12;
constexpr double kExactParam = 1e-12;

struct Scaling {
  double factor;
  bool dyadic;  // scaling keeps the data exact
};
const Scaling kScalings[] = {{1.0, true}, {0x1p-9, true}, {2.0, true}, {0.002, false}};

// Checks a kernel answer against a hand-derived one; `point_ok` verifies the contact point
// lies on both features (given the kernel's own angle).
void expect_answer(const RotationHit& k, bool hit, double angle, std::optional<double> s,
                   std::optional<double> t, const std::string& trace) {
  SCOPED_TRACE(trace);
  EXPECT_FALSE(has_nan(k));
  ASSERT_EQ(is_hit(k), hit) << "angle " << describe(k.angle);
  if (!hit) return;
  EXPECT_NEAR(k.angle, angle, kExactAngle);
  if (s) {
    EXPECT_NEAR(k.s, *s, kExactParam);
  }
  if (t) {
    EXPECT_NEAR(k.t, *t, kExactParam);
  }
}

struct PlaneCase {
  const char* name;
  Vec3 p, n;
  double c, sense, max_angle;
  bool hit;
  double angle = 0.0;
  Vec3 point = {};
  bool exact_only = false;  // depends on exact data (tangency): dyadic scalings only
};

std::vector<PlaneCase> plane_cases() {
  return {
      {"x = 3 from outside, +1", {5, 0, 0}, {1, 0, 0}, 3, 1, kTwoPi, true, kA43, {3, 4, 0}},
      {"x = 3 from outside, -1", {5, 0, 0}, {1, 0, 0}, 3, -1, kTwoPi, true, kA43, {3, -4, 0}},
      // Entered from x < 3: the point starts behind, leaves at (3, 4), re-enters at (3, -4).
      {"entered from x < 3", {5, 0, 0}, {-1, 0, 0}, -3, 1, kTwoPi, true, kTwoPi - kA43,
       {3, -4, 0}},
      {"entered from x < 3, max_angle 5", {5, 0, 0}, {-1, 0, 0}, -3, 1, 5.0, false},
      {"max_angle 1e-9 short", {5, 0, 0}, {1, 0, 0}, 3, 1, kA43 - 1e-9, false},
      {"max_angle 1e-9 past", {5, 0, 0}, {1, 0, 0}, 3, 1, kA43 + 1e-9, true, kA43, {3, 4, 0}},
      {"max_angle 1e-12 past", {5, 0, 0}, {1, 0, 0}, 3, 1, kA43 + 1e-12, true, kA43, {3, 4, 0}},
      // x + z = 4 at z = 1 is x = 3 again.
      {"tilted x + z = 4", {5, 0, 1}, {1, 0, 1}, 4, 1, kTwoPi, true, kA43, {3, 4, 1}},
      {"tilted, N not unit", {5, 0, 1}, {4, 0, 4}, 16, 1, kTwoPi, true, kA43, {3, 4, 1}},
      // A = 0: N parallel to the axis, the circle in a plane z = const.
      {"A = 0, circle in the plane", {5, 0, 1}, {0, 0, 1}, 1, 1, kTwoPi, false},
      {"A = 0, circle in front", {5, 0, 1.5}, {0, 0, 1}, 1, 1, kTwoPi, false},
      {"A = 0, circle behind", {5, 0, 0.5}, {0, 0, 1}, 1, -1, kTwoPi, false},
      {"on the axis, on the plane", {0, 0, 0}, {1, 0, 0}, 0, 1, kTwoPi, false},
      {"on the axis, tilted plane", {0, 0, 2}, {1, 0, 1}, 2, -1, kTwoPi, false},
      // On the plane now: velocity (-4, 3, 0) . (1, 0, 0) < 0 moves in (angle 0); the other
      // sense moves out and meets the plane again at (3, -4) after 2 A43.
      {"contact now, moving in", {3, 4, 0}, {1, 0, 0}, 3, 1, kTwoPi, true, 0.0, {3, 4, 0}},
      {"contact now, moving out", {3, 4, 0}, {1, 0, 0}, 3, -1, kTwoPi, true, 2 * kA43,
       {3, -4, 0}},
      // Tangency (B^2 - AC = 0 in the paper's terms): the circle only touches the plane.
      {"graze now", {5, 0, 0}, {1, 0, 0}, 5, 1, kTwoPi, false, 0, {}, true},
      {"graze now, -1", {5, 0, 0}, {-1, 0, 0}, -5, -1, kTwoPi, false, 0, {}, true},
      {"graze at (3, 4)", {5, 0, 0}, {3, 4, 0}, 25, 1, kTwoPi, false, 0, {}, true},
      {"graze at (3, 4), from inside", {5, 0, 0}, {-3, -4, 0}, -25, -1, kTwoPi, false, 0, {},
       true},
      // (3, 4, 12) . (5 cos, 5 sin, 1) = 25 cos(psi - beta) + 12 <= 37.
      {"graze, tilted plane", {5, 0, 1}, {3, 4, 12}, 37, 1, kTwoPi, false, 0, {}, true},
      // Plane x = x_n: the unit circle from (0, -1) pokes through it for |psi| < alpha.
      // The plane x = 1 + 2^-40 misses the unit circle by 2^-40: no contact at all.
      {"near miss by 2^-40", {0, -1, 0}, {-1, 0, 0}, -(1 + 0x1p-40), 1, kTwoPi, false},
      {"near miss by 2^-40, -1", {0, -1, 0}, {1, 0, 0}, 1 + 0x1p-40, -1, kTwoPi, false},
      {"alpha past tangency, front toward axis, +1", {0, -1, 0}, {-1, 0, 0}, -kXn, 1, kTwoPi,
       true, kPi / 2 - kAlpha, {kXn, -kSinAlpha, 0}, true},
      {"alpha past tangency, front away, +1", {0, -1, 0}, {1, 0, 0}, kXn, 1, kTwoPi, true,
       kPi / 2 + kAlpha, {kXn, kSinAlpha, 0}, true},
      {"alpha past tangency, front toward axis, -1", {0, -1, 0}, {-1, 0, 0}, -kXn, -1, kTwoPi,
       true, 1.5 * kPi - kAlpha, {kXn, kSinAlpha, 0}, true},
      {"alpha past tangency, front away, -1", {0, -1, 0}, {1, 0, 0}, kXn, -1, kTwoPi, true,
       1.5 * kPi + kAlpha, {kXn, -kSinAlpha, 0}, true},
  };
}

TEST(RotationPointPlane, HandBuiltCases) {
  for (const PlaneCase& c : plane_cases()) {
    for (const Scaling& sc : kScalings) {
      if (c.exact_only && !sc.dyadic) continue;
      for (const bool mirrored : {false, true}) {
        const double f = sc.factor;
        Vec3 p = f * c.p, n = c.n, point = f * c.point;
        double sense = c.sense;
        if (mirrored) {
          p = mirror(p);
          n = mirror(n);
          point = mirror(point);
          sense = -sense;
        }
        const std::string trace = std::string(c.name) + (mirrored ? " (mirrored)" : "") +
                                  " at scale " + describe(f);
        const RotationHit k = rotation_point_plane(p, n, c.c * f, sense, c.max_angle);
        expect_answer(k, c.hit, c.angle, {}, {}, trace);
        if (is_hit(k) && c.hit) {
          EXPECT_LE(distance(wide(k.point), wide(point)), 1e-11 * f) << trace;
        }
      }
    }
  }
}

struct TriangleCase {
  const char* name;
  Vec3 p, n0, n1, n2;
  double sense, max_angle;
  bool hit;
  double angle = 0.0;
  std::optional<double> s = {}, t = {};
  bool exact_only = false;
};

// Shifts every corner by d (in the triangle's plane, so the plane does not change).
TriangleCase shifted(TriangleCase c, const char* name, Vec3 d, bool hit) {
  c.name = name;
  c.n0 += d;
  c.n1 += d;
  c.n2 += d;
  c.hit = hit;
  c.s = c.t = std::nullopt;
  return c;
}

std::vector<TriangleCase> triangle_cases() {
  // Triangles in the plane x + z = 3, outward normal along +(1, 0, 1); p = (5, 0, 0) meets the
  // plane at q = (3, 4, 0) after A43 (sense +1), moving with velocity (-4, 3, 0): into it.
  const Vec3 p{5, 0, 0};
  // Centroid (4 + 4 + 1, 3 + 5 + 4, -1 - 1 + 2) / 3 = q; n1 - n0 = (0, 2, 0) is horizontal.
  const TriangleCase centroid{"centroid, n10z = 0", p, {4, 3, -1}, {4, 5, -1}, {1, 4, 2}, 1,
                              kTwoPi, true, kA43, 1.0 / 3, 1.0 / 3};
  // q is the midpoint of n1 n2 = (4, 3, -1) (2, 5, 1): s = t = 1/2, s + t = 1. The corner
  // n0 = (2, 3, 1) is at q + (-1, -1, 1), an in-plane direction.
  const TriangleCase edge{"edge n1-n2 (s + t = 1)", p, {2, 3, 1}, {4, 3, -1}, {2, 5, 1}, 1,
                          kTwoPi, true, kA43, 0.5, 0.5};
  const TriangleCase corner{"vertex n0", p, {3, 4, 0}, {4, 3, -1}, {4, 5, -1}, 1, kTwoPi, true,
                            kA43, 0.0, 0.0};
  const double d20 = 0x1p-20, d33 = 0x1p-33;
  // A large triangle holding both crossings (3, 4, 0) (s = 8/15, t = 1/3) and (3, -4, 0)
  // (s = 2/15, t = 1/3) of its plane: n10 = (0, 20, 0), n20 = (-3, 10, 3).
  const Vec3 b0{4, -10, -1}, b1{4, 10, -1}, b2{1, 0, 2};
  return {
      centroid,
      // The same corners listed from n1: now n2 - n0 = (0, -2, 0) is the horizontal edge, the
      // paper's n20z = 0 (division by zero in A.27).
      {"centroid, n20z = 0", p, {4, 5, -1}, {1, 4, 2}, {4, 3, -1}, 1, kTwoPi, true, kA43,
       1.0 / 3, 1.0 / 3},
      edge,
      // q on the other two edges and at each corner.
      {"edge n0-n2 (s = 0)", p, {4, 3, -1}, {4, 5, -1}, {2, 5, 1}, 1, kTwoPi, true, kA43, 0.0,
       0.5},
      {"edge n0-n1 (t = 0)", p, {2, 5, 1}, {4, 3, -1}, {4, 5, -1}, 1, kTwoPi, true, kA43, 0.5,
       0.0},
      corner,
      {"vertex n1", p, {4, 5, -1}, {3, 4, 0}, {4, 3, -1}, 1, kTwoPi, true, kA43, 1.0, 0.0},
      {"vertex n2", p, {4, 3, -1}, {4, 5, -1}, {3, 4, 0}, 1, kTwoPi, true, kA43, 0.0, 1.0},
      // Shifting the edge triangle towards its corner n0 by d (-1, -1, 1) leaves q outside with
      // s = t = (1 + d) / 2: outside by 2^-33 (1.2e-10), far beyond the 1e-12 slack.
      shifted(edge, "outside edge by 2^-20", d20 * Vec3{-1, -1, 1}, false),
      shifted(edge, "outside edge by 2^-33", d33 * Vec3{-1, -1, 1}, false),
      shifted(edge, "inside edge by 2^-33", d33 * Vec3{1, 1, -1}, true),
      // Shifting the vertex triangle along (1, 0, -1) (towards its inside) leaves q outside its
      // corner with s = t = -d / 2.
      shifted(corner, "outside vertex by 2^-33", d33 * Vec3{1, 0, -1}, false),
      // Corners in clockwise order: outward normal -(1, 0, 1). Sense +1 moves out of it at q;
      // sense -1 first passes (3, -4, 0) (not on the triangle), then moves into it at q.
      {"clockwise, +1", p, {4, 3, -1}, {1, 4, 2}, {4, 5, -1}, 1, kTwoPi, false},
      {"clockwise, -1", p, {4, 3, -1}, {1, 4, 2}, {4, 5, -1}, -1, kTwoPi, true, kTwoPi - kA43,
       1.0 / 3, 1.0 / 3},
      {"max_angle 1e-9 short", p, {4, 3, -1}, {4, 5, -1}, {1, 4, 2}, 1, kA43 - 1e-9, false},
      {"max_angle 1e-9 past", p, {4, 3, -1}, {4, 5, -1}, {1, 4, 2}, 1, kA43 + 1e-9, true, kA43,
       1.0 / 3, 1.0 / 3},
      {"max_angle 1e-12 past", p, {4, 3, -1}, {4, 5, -1}, {1, 4, 2}, 1, kA43 + 1e-12, true,
       kA43, 1.0 / 3, 1.0 / 3},
      // A = 0: a face perpendicular to the axis, the circle in its plane or parallel to it.
      {"A = 0, circle in the face's plane", {5, 0, 1}, {-10, -10, 1}, {10, -10, 1}, {0, 10, 1},
       1, kTwoPi, false},
      {"A = 0, circle in the plane, clockwise", {5, 0, 1}, {-10, -10, 1}, {0, 10, 1},
       {10, -10, 1}, -1, kTwoPi, false},
      {"A = 0, circle above", {5, 0, 1.5}, {-10, -10, 1}, {10, -10, 1}, {0, 10, 1}, 1, kTwoPi,
       false},
      // The moving point on the axis does not move, even on the face (plane x = 0).
      {"point on the axis, on the face", {0, 0, 0}, {0, -1, -1}, {0, 1, -1}, {0, 0, 1}, 1, kTwoPi,
       false},
      {"point on the axis, on the face, -1", {0, 0, 0.5}, {0, -1, -1}, {0, 1, -1}, {0, 0, 1}, -1,
       kTwoPi, false},
      // On the face now (at its centroid): sense +1 moves in (angle 0); sense -1 moves out and
      // its other crossing (3, -4, 0) is off this face, or on the large face.
      {"contact now, moving in", {3, 4, 0}, {4, 3, -1}, {4, 5, -1}, {1, 4, 2}, 1, kTwoPi, true,
       0.0, 1.0 / 3, 1.0 / 3},
      {"contact now, moving out", {3, 4, 0}, {4, 3, -1}, {4, 5, -1}, {1, 4, 2}, -1, kTwoPi,
       false},
      {"contact now, moving in, large face", {3, 4, 0}, b0, b1, b2, 1, kTwoPi, true, 0.0,
       8.0 / 15, 1.0 / 3},
      {"contact now, moving out, large face", {3, 4, 0}, b0, b1, b2, -1, kTwoPi, true, 2 * kA43,
       2.0 / 15, 1.0 / 3},
      // The unit circle from (0, -1, 0) touches the face x = 1 at (1, 0, 0), its centroid.
      {"graze", {0, -1, 0}, {1, -1, -1}, {1, 1, -1}, {1, 0, 1}, 1, kTwoPi, false, 0, {}, {}, true},
      {"graze, -1", {0, -1, 0}, {1, -1, -1}, {1, 1, -1}, {1, 0, 1}, -1, kTwoPi, false, 0, {}, {},
       true},
      {"graze, clockwise", {0, -1, 0}, {1, -1, -1}, {1, 0, 1}, {1, 1, -1}, 1, kTwoPi, false, 0, {},
       {}, true},
      // Face x = x_n (outward +x): sense +1 moves into it where the circle comes back, at
      // pi/2 + alpha; with the corners swapped (outward -x), where it pokes through, at
      // pi/2 - alpha. t = 1/2 on both: n20 = (0, 1, 2) or n10 = (0, 1, 2) reaches z = 0 halfway.
      {"alpha past tangency, outward +x", {0, -1, 0}, {kXn, -1, -1}, {kXn, 1, -1}, {kXn, 0, 1}, 1,
       kTwoPi, true, kPi / 2 + kAlpha, 0.25 + kSinAlpha / 2, 0.5, true},
      {"alpha past tangency, outward -x", {0, -1, 0}, {kXn, -1, -1}, {kXn, 0, 1}, {kXn, 1, -1}, 1,
       kTwoPi, true, kPi / 2 - kAlpha, 0.5, 0.25 - kSinAlpha / 2, true},
  };
}

TEST(RotationPointTriangle, HandBuiltCases) {
  for (const TriangleCase& c : triangle_cases()) {
    for (const Scaling& sc : kScalings) {
      if (c.exact_only && !sc.dyadic) continue;
      for (const bool mirrored : {false, true}) {
        const double f = sc.factor;
        Vec3 p = f * c.p, n0 = f * c.n0, n1 = f * c.n1, n2 = f * c.n2;
        double sense = c.sense;
        // y -> -y reverses the corners' order: swap n1, n2 (and s, t).
        const std::optional<double> s = mirrored ? c.t : c.s, t = mirrored ? c.s : c.t;
        if (mirrored) {
          p = mirror(p);
          n0 = mirror(n0);
          const Vec3 m1 = mirror(n2), m2 = mirror(n1);
          n1 = m1;
          n2 = m2;
          sense = -sense;
        }
        const std::string trace = std::string(c.name) + (mirrored ? " (mirrored)" : "") +
                                  " at scale " + describe(f);
        const RotationHit k = rotation_point_triangle(p, n0, n1, n2, sense, c.max_angle);
        expect_answer(k, c.hit, c.angle, s, t, trace);
        if (is_hit(k)) {
          // The point is the turned p and lies on the triangle at (s, t).
          const double tol = 1e-12 * scale_of({p, n0, n1, n2});
          EXPECT_LE(distance(turned_wide(p, sense, k.angle), wide(k.point)), tol) << trace;
          const rot::RVec at = wide(n0) + Real(k.s) * (wide(n1) - wide(n0)) +
                               Real(k.t) * (wide(n2) - wide(n0));
          EXPECT_LE(distance(at, wide(k.point)), tol) << trace;
        }
      }
    }
  }
}

struct EdgeCase {
  const char* name;
  Vec3 m0, m1, n0, n1, bn;
  double sense, max_angle;
  bool hit;
  double angle = 0.0;
  std::optional<double> s = {}, t = {};
  bool exact_only = false;
  // The lines touch over a whole overlap at once (g has a double root there): out of the
  // brute-force reference's reach, which tracks sign changes.
  bool infinite_contact = false;
};

std::vector<EdgeCase> edge_cases() {
  // A vertical moving segment at radius 5 meets the fixed segment y = 4 (x in [2, 4]) at
  // (3, 4, 0) after A43 with sense +1, moving (-4, 3, 0): from the y < 4 side. The contact
  // normal d = (0, 0, 2) x (2, 0, 0) = (0, 4, 0), oriented by bn.
  const Vec3 vm0{5, 0, -1}, vm1{5, 0, 1}, hn0{2, 4, 0}, hn1{4, 4, 0};
  // Tilted moving segment m(s) = (5, 4s, 2s): at z = 1 (s = 1/2) it is (5, 2, 1), radius^2 29,
  // which (2, 5, 1) shares; the angle between them is atan2(21, 20) (tan = (5/2 - 2/5) / 2).
  //  - fixed (1 + 2t, 5, 1): radius^2 (1 + 2t)^2 + 25 = 29 at t = 1/2 (or t = -3/2);
  //    d = em x (2, 0, 0) with em = (-84, 80, 58) / 29: d = (0, 4, -160/29), velocity at (2, 5)
  //    (-5, 2, 0): v . d = 8 > 0, so only bn with bn . d < 0 (e.g. -y) makes it an approach;
  //  - fixed (1 + 2t, 5, 2t): s = t, 25 + 16 t^2 = (1 + 2t)^2 + 25 at t = 1/2 (or -1/6);
  //    d = (160, 284, -160) / 29, v . d = -232 / 29 < 0: an approach for bn . d > 0 (e.g. +y).
  const double a2120 = std::atan2(21.0, 20.0);
  // Same slope, |Q| = |S| (A = 0, linear): m(s) = (3 + 2s, 0, 2s), n(t) = (0, -5 + 2t, 2t):
  // s = t, (3 + 2s)^2 = (-5 + 2s)^2, i.e. 9 + 12 s = 25 - 20 s, s = 1/2: (4, 0, 1) meets
  // (0, -4, 1) after a quarter turn with sense -1. d = (0, -2, 2) x (0, 2, 2) = (-8, 0, 0),
  // velocity (-4, 0, 0): an approach for bn = +x.
  // Parallel lines (direction (1, 0, 1), A = 0): m(s) = (-3 + 2s, 1, -3 + 2s), n(t) =
  // (-2 + 2t, 2, -3 + 2t): (-2, 1, -2) and (-1, 2, -2) (s = t = 1/2), radius^2 5, angle
  // -atan2(3, 4) (sense -1: atan2(3, 4)). d = (1.6, -1.2, 2) x (2, 0, 2) = (-2.4, 0.8, 2.4),
  // velocity (2, 1, 0) (sense -1): v . d = -4, an approach for bn . d > 0.
  const double a34 = std::atan2(3.0, 4.0);
  // Equal distance from the axis (the infinite contact): n = the moving segment turned by A43,
  // exactly ((x, y) -> (3x - 4y, 4x + 3y) / 5 on multiples of 5). Every point meets its partner
  // after A43; the kernel reports an end of the overlap. bn = (4, -3, 0) minus its part along
  // n10 = (-1, 7, 2) gives d = (4, -3, 0) + 25/54 (-1, 7, 2), against the velocity at both ends.
  const Vec3 em0{5, 0, 0}, em1{10, 5, 2};
  return {
      {"vertical vs horizontal, approaching", vm0, vm1, hn0, hn1, {0, -1, 0}, 1, kTwoPi, true,
       kA43, 0.5, 0.5},
      {"vertical vs horizontal, bn reversed", vm0, vm1, hn0, hn1, {0, 1, 0}, 1, kTwoPi, false},
      // Sense -1 reaches (3, 4) only after 2 pi - A43 (x = -3 is off the segment), from y > 4.
      {"vertical vs horizontal, -1", vm0, vm1, hn0, hn1, {0, 1, 0}, -1, kTwoPi, true,
       kTwoPi - kA43, 0.5, 0.5},
      {"vertical vs horizontal, -1, bn reversed", vm0, vm1, hn0, hn1, {0, -1, 0}, -1, kTwoPi,
       false},
      {"max_angle 1e-9 short", vm0, vm1, hn0, hn1, {0, -1, 0}, 1, kA43 - 1e-9, false},
      {"max_angle 1e-9 past", vm0, vm1, hn0, hn1, {0, -1, 0}, 1, kA43 + 1e-9, true, kA43, 0.5,
       0.5},
      {"max_angle 1e-12 past", vm0, vm1, hn0, hn1, {0, -1, 0}, 1, kA43 + 1e-12, true, kA43, 0.5,
       0.5},
      // Contact exactly at both segments' ends, and 2^-30 beyond either end.
      {"ends meet (s = 0, t = 0)", {5, 0, 0}, {5, 0, 2}, {3, 4, 0}, {4, 4, 0}, {0, -1, 0}, 1,
       kTwoPi, true, kA43, 0.0, 0.0},
      {"ends meet (s = 1, t = 1)", {5, 0, 2}, {5, 0, 0}, {4, 4, 0}, {3, 4, 0}, {0, -1, 0}, 1,
       kTwoPi, true, kA43, 1.0, 1.0},
      {"fixed end 2^-30 short", {5, 0, 0}, {5, 0, 2}, {3 + 0x1p-30, 4, 0}, {4, 4, 0}, {0, -1, 0},
       1, kTwoPi, false},
      {"moving end 2^-30 short", {5, 0, 0x1p-30}, {5, 0, 2}, {3, 4, 0}, {4, 4, 0}, {0, -1, 0}, 1,
       kTwoPi, false},
      {"tilted vs horizontal", {5, 0, 0}, {5, 4, 2}, {1, 5, 1}, {3, 5, 1}, {0, -1, 0}, 1, kTwoPi,
       true, a2120, 0.5, 0.5},
      {"tilted vs horizontal, bn reversed", {5, 0, 0}, {5, 4, 2}, {1, 5, 1}, {3, 5, 1}, {0, 1, 0},
       1, kTwoPi, false},
      {"tilted vs tilted", {5, 0, 0}, {5, 4, 2}, {1, 5, 0}, {3, 5, 2}, {0, 1, 0}, 1, kTwoPi, true,
       a2120, 0.5, 0.5},
      {"tilted vs tilted, bn reversed", {5, 0, 0}, {5, 4, 2}, {1, 5, 0}, {3, 5, 2}, {0, -1, 0}, 1,
       kTwoPi, false},
      {"A = 0 (|Q| = |S|), -1", {3, 0, 0}, {5, 0, 2}, {0, -5, 0}, {0, -3, 2}, {1, 0, 0}, -1,
       kTwoPi, true, kPi / 2, 0.5, 0.5},
      {"A = 0 (|Q| = |S|), +1 moves out", {3, 0, 0}, {5, 0, 2}, {0, -5, 0}, {0, -3, 2}, {1, 0, 0},
       1, kTwoPi, false},
      {"A = 0 (|Q| = |S|), +1, bn reversed", {3, 0, 0}, {5, 0, 2}, {0, -5, 0}, {0, -3, 2},
       {-1, 0, 0}, 1, kTwoPi, true, 1.5 * kPi, 0.5, 0.5},
      {"parallel lines", {-3, 1, -3}, {-1, 1, -1}, {-2, 2, -3}, {0, 2, -1}, {-3, 1, 3}, -1, kTwoPi,
       true, a34, 0.5, 0.5},
      {"parallel lines, bn reversed", {-3, 1, -3}, {-1, 1, -1}, {-2, 2, -3}, {0, 2, -1},
       {3, -1, -3}, -1, kTwoPi, false},
      {"parallel lines, +1", {-3, 1, -3}, {-1, 1, -1}, {-2, 2, -3}, {0, 2, -1}, {3, -1, -3}, 1,
       kTwoPi, true, kTwoPi - a34, 0.5, 0.5},
      {"equal distance, full overlap", em0, em1, {3, 4, 0}, {2, 11, 2}, {4, -3, 0}, 1, kTwoPi,
       true, kA43, {}, {}, false, true},
      {"equal distance, full overlap, -1", em0, em1, {3, 4, 0}, {2, 11, 2}, {4, -3, 0}, -1,
       kTwoPi, false},
      {"equal distance, full overlap, -1, bn reversed", em0, em1, {3, 4, 0}, {2, 11, 2},
       {-4, 3, 0}, -1, kTwoPi, true, kTwoPi - kA43, {}, {}, false, true},
      // n = the turned copy of m(s), s in [1/2, 3/2]: overlap s in [1/2, 1], t in [0, 1/2].
      {"equal distance, partial overlap", em0, em1, {2.5, 7.5, 1}, {1.5, 14.5, 3}, {4, -3, 0}, 1,
       kTwoPi, true, kA43, {}, {}, false, true},
      // The turned copy of s in [1/4, 3/4], inside the moving segment: the overlap ends are the
      // fixed segment's (t = 0 at s = 1/4, t = 1 at s = 3/4).
      {"equal distance, fixed inside moving", em0, em1, {2.75, 5.75, 0.5}, {2.25, 9.25, 1.5},
       {4, -3, 0}, 1, kTwoPi, true, kA43, {}, {}, false, true},
      // The turned copy of s in [-1/2, 3/2], containing the moving segment (s = 0 at t = 1/4).
      {"equal distance, moving inside fixed", em0, em1, {3.5, 0.5, -1}, {1.5, 14.5, 3},
       {4, -3, 0}, 1, kTwoPi, true, kA43, {}, {}, false, true},
      // The turned copy of s in [3/2, 5/2]: heights 3..5 against 0..2, no common point.
      {"equal distance, no overlap", em0, em1, {1.5, 14.5, 3}, {0.5, 21.5, 5}, {4, -3, 0}, 1,
       kTwoPi, false},
      // Parallel vertical segments on one cylinder (the same infinite contact), and apart.
      {"both vertical, same radius", {5, 0, 0}, {5, 0, 2}, {3, 4, 1}, {3, 4, 3}, {4, -3, 0}, 1,
       kTwoPi, true, kA43, {}, {}, false, true},
      {"both vertical, different radius", {5, 0, 0}, {5, 0, 2}, {3, 4.5, 1}, {3, 4.5, 3},
       {4, -3, 0}, 1, kTwoPi, false},
      // Two rulings of x^2 + y^2 - z^2 = 1: every meeting is tangent to the hyperboloid, and the
      // velocity lies in it: all grazes, never a hit.
      {"two rulings, +x, +1", {1, -1, -1}, {1, 1, 1}, {1, 1, -1}, {1, -1, 1}, {1, 0, 0}, 1, kTwoPi,
       false},
      {"two rulings, +x, -1", {1, -1, -1}, {1, 1, 1}, {1, 1, -1}, {1, -1, 1}, {1, 0, 0}, -1,
       kTwoPi, false},
      {"two rulings, -x, +1", {1, -1, -1}, {1, 1, 1}, {1, 1, -1}, {1, -1, 1}, {-1, 0, 0}, 1,
       kTwoPi, false},
      {"two rulings, -x, -1", {1, -1, -1}, {1, 1, 1}, {1, 1, -1}, {1, -1, 1}, {-1, 0, 0}, -1,
       kTwoPi, false},
      // The vertical unit-radius segment from angle -pi/2 sweeps the cylinder r = 1, which the
      // line x = 1 touches at (1, 0, 0) (B^2 - AC = 0): a graze, never a hit.
      {"tangent, +1, bn -x", {0, -1, -1}, {0, -1, 1}, {1, -1, 0}, {1, 1, 0}, {-1, 0, 0}, 1, kTwoPi,
       false, 0, {}, {}, true},
      {"tangent, +1, bn +x", {0, -1, -1}, {0, -1, 1}, {1, -1, 0}, {1, 1, 0}, {1, 0, 0}, 1, kTwoPi,
       false, 0, {}, {}, true},
      {"tangent, -1, bn -x", {0, -1, -1}, {0, -1, 1}, {1, -1, 0}, {1, 1, 0}, {-1, 0, 0}, -1,
       kTwoPi, false, 0, {}, {}, true},
      {"tangent, -1, bn +x", {0, -1, -1}, {0, -1, 1}, {1, -1, 0}, {1, 1, 0}, {1, 0, 0}, -1, kTwoPi,
       false, 0, {}, {}, true},
      // The line x = 1 + 2^-40 misses the cylinder r = 1 by 2^-40.
      {"near miss by 2^-40", {0, -1, -1}, {0, -1, 1}, {1 + 0x1p-40, -1, 0}, {1 + 0x1p-40, 1, 0},
       {-1, 0, 0}, 1, kTwoPi, false},
      {"near miss by 2^-40, bn +x", {0, -1, -1}, {0, -1, 1}, {1 + 0x1p-40, -1, 0},
       {1 + 0x1p-40, 1, 0}, {1, 0, 0}, -1, kTwoPi, false},
      // The line x = x_n cuts the cylinder at angles -alpha and +alpha. With d = (-4, 0, 0)
      // oriented by bn, sense +1 moves into bn = -x at -alpha (pi/2 - alpha, t = (1 - sin) / 2)
      // and into bn = +x at +alpha; sense -1 the other way round.
      {"alpha past tangency, +1, bn -x", {0, -1, -1}, {0, -1, 1}, {kXn, -1, 0}, {kXn, 1, 0},
       {-1, 0, 0}, 1, kTwoPi, true, kPi / 2 - kAlpha, 0.5, (1 - kSinAlpha) / 2, true},
      {"alpha past tangency, +1, bn +x", {0, -1, -1}, {0, -1, 1}, {kXn, -1, 0}, {kXn, 1, 0},
       {1, 0, 0}, 1, kTwoPi, true, kPi / 2 + kAlpha, 0.5, (1 + kSinAlpha) / 2, true},
      {"alpha past tangency, -1, bn -x", {0, -1, -1}, {0, -1, 1}, {kXn, -1, 0}, {kXn, 1, 0},
       {-1, 0, 0}, -1, kTwoPi, true, 1.5 * kPi - kAlpha, 0.5, (1 + kSinAlpha) / 2, true},
      {"alpha past tangency, -1, bn +x", {0, -1, -1}, {0, -1, 1}, {kXn, -1, 0}, {kXn, 1, 0},
       {1, 0, 0}, -1, kTwoPi, true, 1.5 * kPi + kAlpha, 0.5, (1 - kSinAlpha) / 2, true},
      // Both in the plane z = 0, turning away from the fixed end (see EdgeEdgeInOnePlane).
      {"one plane z = 0, turning away", {2, 0, 0}, {3, 0, 0}, {1.5, 4, 0}, {1.5, 2, 0},
       {-1, 1, 0}, 1, kTwoPi, false},
      // The moving segment on the axis does not move; the fixed one passes through it.
      {"moving segment on the axis", {0, 0, -1}, {0, 0, 1}, {-1, 0, 0}, {1, 0, 0}, {0, 1, 0}, 1,
       kTwoPi, false},
      {"moving segment on the axis, -1", {0, 0, -1}, {0, 0, 1}, {-1, 0, 0}, {1, 0, 0}, {0, -1, 0},
       -1, kTwoPi, false},
      // A bar through the axis, (-1, 0, 0) to (1, 0, 0): its +x half reaches the vertical fixed
      // segment at (1/2, 1/2) after pi/4, where x = sqrt(1/2), s = (1 + sqrt(1/2)) / 2;
      // d = (sqrt2, sqrt2, 0) x (0, 0, 2) ~ (1, -1, 0), velocity (-1/2, 1/2, 0): an approach.
      // Sense -1: both halves meet it from the other side.
      {"bar through the axis", {-1, 0, 0}, {1, 0, 0}, {0.5, 0.5, -1}, {0.5, 0.5, 1}, {1, -1, 0}, 1,
       kTwoPi, true, kPi / 4, (1 + std::sqrt(0.5)) / 2, 0.5},
      {"bar through the axis, -1", {-1, 0, 0}, {1, 0, 0}, {0.5, 0.5, -1}, {0.5, 0.5, 1},
       {1, -1, 0}, -1, kTwoPi, false},
      // Touching now at (5, 0, 0): d = (0, 0, 2) x (2, 2, 0) = (-4, 4, 0), oriented to (4, -4, 0)
      // by bn; velocity (0, 5, 0) moves in (angle 0); sense -1 moves out, and the line's other
      // meeting with the cylinder (t = -2) is off the segment.
      {"contact now, moving in", {5, 0, -1}, {5, 0, 1}, {4, -1, 0}, {6, 1, 0}, {1, -1, 0}, 1,
       kTwoPi, true, 0.0, 0.5, 0.5},
      {"contact now, moving out", {5, 0, -1}, {5, 0, 1}, {4, -1, 0}, {6, 1, 0}, {1, -1, 0}, -1,
       kTwoPi, false},
      // Flat radial moving segment against a vertical fixed one at (3, 4): d = (1.2, 1.6, 0) x
      // (0, 0, 2) = (3.2, -2.4, 0), velocity (-4, 3, 0): an approach for bn = (4, -3, 0).
      {"flat moving vs vertical fixed", {4, 0, 0}, {6, 0, 0}, {3, 4, -1}, {3, 4, 1}, {4, -3, 0}, 1,
       kTwoPi, true, kA43, 0.5, 0.5},
  };
}

TEST(RotationEdgeEdge, HandBuiltCases) {
  for (const EdgeCase& c : edge_cases()) {
    for (const Scaling& sc : kScalings) {
      if (c.exact_only && !sc.dyadic) continue;
      for (const bool mirrored : {false, true}) {
        const double f = sc.factor;
        Vec3 m0 = f * c.m0, m1 = f * c.m1, n0 = f * c.n0, n1 = f * c.n1, bn = c.bn;
        double sense = c.sense;
        if (mirrored) {
          m0 = mirror(m0);
          m1 = mirror(m1);
          n0 = mirror(n0);
          n1 = mirror(n1);
          bn = mirror(bn);
          sense = -sense;
        }
        const std::string trace = std::string(c.name) + (mirrored ? " (mirrored)" : "") +
                                  " at scale " + describe(f);
        const RotationHit k = rotation_edge_edge(m0, m1, n0, n1, bn, sense, c.max_angle);
        expect_answer(k, c.hit, c.angle, c.s, c.t, trace);
        if (is_hit(k)) {
          // The point is n(t) and the turned m(s), whichever end of an overlap was reported.
          const double tol = 1e-12 * scale_of({m0, m1, n0, n1});
          const rot::RVec on_n = wide(n0) + Real(k.t) * (wide(n1) - wide(n0));
          const rot::RVec m_s = wide(m0) + Real(k.s) * (wide(m1) - wide(m0));
          const rot::RVec on_m =
              rot::turned(m_s, std::cos(Real(k.angle)), Real(sense) * std::sin(Real(k.angle)));
          EXPECT_LE(distance(on_n, wide(k.point)), tol) << trace;
          EXPECT_LE(distance(on_m, wide(k.point)), tol) << trace;
          EXPECT_TRUE(k.s >= 0 && k.s <= 1 && k.t >= 0 && k.t <= 1) << trace;
        }
      }
    }
  }
}

// The brute-force references themselves, on a few of the hand-built answers: a reference that
// cannot reproduce these would make the campaigns meaningless.
TEST(RotationReference, ReproducesHandBuiltAnswers) {
  for (const TriangleCase& c : triangle_cases()) {
    const auto r = rot::brute_force_point_triangle(c.p, c.n0, c.n1, c.n2, c.sense, c.max_angle);
    if (r.event.degenerate || r.event.ambiguous) continue;  // exact boundary / graze cases
    SCOPED_TRACE(c.name);
    EXPECT_EQ(r.event.hit, c.hit);
    if (c.hit && r.event.hit) {
      EXPECT_NEAR(static_cast<double>(r.event.angle), c.angle, 1e-14);
    }
  }
  long decided = 0;
  for (const EdgeCase& c : edge_cases()) {
    const auto r =
        rot::brute_force_edge_edge(c.m0, c.m1, c.n0, c.n1, c.bn, c.sense, c.max_angle);
    if (c.infinite_contact || r.event.degenerate || r.event.ambiguous) continue;
    SCOPED_TRACE(c.name);
    ++decided;
    EXPECT_EQ(r.event.hit, c.hit);
    if (c.hit && r.event.hit) {
      EXPECT_NEAR(static_cast<double>(r.event.angle), c.angle, 1e-14);
    }
  }
  EXPECT_GE(decided, 15);
  for (const PlaneCase& c : plane_cases()) {
    const auto r = rot::brute_force_point_plane(c.p, c.n, c.c, c.sense, c.max_angle);
    if (r.event.degenerate || r.event.ambiguous) continue;
    SCOPED_TRACE(c.name);
    EXPECT_EQ(r.event.hit, c.hit);
    if (c.hit && r.event.hit) {
      EXPECT_NEAR(static_cast<double>(r.event.angle), c.angle, 1e-14);
    }
  }
  // Two crossings 1.2e-4 rad apart, inside one 1.5e-3 rad sampling step: the plane
  // x = 1 - 2^-29 = cos(beta), beta = 2 asin(2^-15), cuts the unit circle only for |psi| < beta.
  // Only the refinement of the sampled extremum can separate them; the kernel must agree.
  const double beta = static_cast<double>(2.0L * std::asin(0x1p-15L)), xb = 1.0 - 0x1p-29;
  for (const double sense : {1.0, -1.0}) {
    const double expected = sense > 0 ? kPi / 2 - beta : 1.5 * kPi - beta;
    const auto r = rot::brute_force_point_plane({0, -1, 0}, {-1, 0, 0}, -xb, sense, kTwoPi);
    EXPECT_TRUE(r.event.hit && !r.event.ambiguous);
    EXPECT_GE(r.event.refined_extrema, 1);
    EXPECT_NEAR(static_cast<double>(r.event.angle), expected, 1e-14);
    const RotationHit k = rotation_point_plane({0, -1, 0}, {-1, 0, 0}, -xb, sense, kTwoPi);
    EXPECT_NEAR(k.angle, expected, 1e-12);
  }
}

// ---------------------------------------------------------------------------------------------
// Consistency between kernels: a shared edge

// A moving point crossing the shared edge of two faces of a convex solid (up to rounding: the
// edge's ends are computed from the crossing point, with non-dyadic coordinates) must be stopped
// by at least one of the faces, at the crossing angle: the inclusive slack exists so that such a
// contact cannot slip between two faces. 20% of the crossings are at a shared corner instead.
TEST(RotationPointTriangle, SharedEdgeCrossingHitsAFace) {
  Rng rng(0x5ba4edULL);
  long cases = 0, both = 0, corner_cases = 0, skipped_earlier = 0, failures = 0;
  for (int i = 0; i < 20000; ++i) {
    const double sense = rng.sign();
    const double rp = rng.uniform(0.5, 3.0), phi = rng.uniform(-kPi, kPi);
    const Vec3 p{rp * std::cos(phi), rp * std::sin(phi), rng.uniform(-1.0, 1.0)};
    const double target = rng.uniform(0.2, 6.0);
    const Vec3 q = turn(p, sense * target);
    const Vec3 v = velocity(q, sense);
    const Vec3 e = rng.unit();
    if (std::fabs(s3d::kern::dot(e, unit(v))) > 0.9) continue;  // edge clearly across the path
    // Outward normals across the edge, both against the velocity (the point enters the solid).
    const Vec3 a = unit(-1.0 * v - s3d::kern::dot(-1.0 * v, e) * e), b = s3d::kern::cross(e, a);
    const double phi1 = rng.uniform(0.1, 1.4), phi2 = rng.uniform(0.1, 1.4);
    const Vec3 nrm1 = std::cos(phi1) * a + std::sin(phi1) * b;
    const Vec3 nrm2 = std::cos(phi2) * a - std::sin(phi2) * b;
    // Each face runs from the edge into the other face's back half-space (convex edge).
    Vec3 f1 = s3d::kern::cross(e, nrm1), f2 = s3d::kern::cross(e, nrm2);
    if (s3d::kern::dot(f1, nrm2) > 0.0) f1 = -f1;
    if (s3d::kern::dot(f2, nrm1) > 0.0) f2 = -f2;
    const bool at_corner = rng.uniform01() < 0.2;
    const double len = rng.uniform(0.2, 0.6), u = at_corner ? 0.0 : rng.uniform(0.1, 0.9);
    const Vec3 ea = q - (u * len) * e, eb = q + ((1.0 - u) * len) * e;
    const Vec3 c1 = ea + (rng.uniform01() * len) * e + rng.uniform(0.1, 0.5) * f1;
    const Vec3 c2 = ea + (rng.uniform01() * len) * e + rng.uniform(0.1, 0.5) * f2;
    // Corners counter-clockwise seen from outside; the two faces list the edge in opposite order.
    Vec3 face1[3] = {ea, eb, c1}, face2[3] = {eb, ea, c2};
    if (s3d::kern::dot(s3d::kern::cross(eb - ea, c1 - ea), nrm1) < 0.0)
      std::swap(face1[0], face1[1]);
    if (s3d::kern::dot(s3d::kern::cross(ea - eb, c2 - eb), nrm2) < 0.0)
      std::swap(face2[0], face2[1]);
    // Only crossings that are the first contact: neither face crossed earlier.
    bool earlier = false;
    for (const Vec3* f : {face1, face2}) {
      const auto r = rot::brute_force_point_triangle(p, f[0], f[1], f[2], sense, target - 1e-6);
      earlier = earlier || r.event.hit || r.event.ambiguous;
    }
    if (earlier) {
      ++skipped_earlier;
      continue;
    }
    ++cases;
    if (at_corner) ++corner_cases;
    const RotationHit k1 = rotation_point_triangle(p, face1[0], face1[1], face1[2], sense, kTwoPi);
    const RotationHit k2 = rotation_point_triangle(p, face2[0], face2[1], face2[2], sense, kTwoPi);
    const double first = std::min(k1.angle, k2.angle);
    const bool ok = !has_nan(k1) && !has_nan(k2) && std::fabs(first - target) <= kAgreeAngle;
    if (is_hit(k1) && is_hit(k2)) ++both;
    if (!ok && ++failures <= kMaxReported) {
      ADD_FAILURE() << (at_corner ? "shared corner" : "shared edge") << ": angles "
                    << describe(k1.angle) << ", " << describe(k2.angle) << ", expected "
                    << describe(target) << " for p=" << describe(p) << " sense=" << sense
                    << " face1=" << describe(face1[0]) << describe(face1[1]) << describe(face1[2])
                    << " face2=" << describe(face2[0]) << describe(face2[1]) << describe(face2[2]);
    }
  }
  std::printf("[ shared   ] point-triangle shared-edge crossings %ld (at a corner %ld), both faces "
              "hit %ld, skipped (earlier contact) %ld\n",
              cases, corner_cases, both, skipped_earlier);
  EXPECT_EQ(failures, 0);
  EXPECT_GE(cases, 10000);
}

// ---------------------------------------------------------------------------------------------
// Contacts that exist now (theta = 0), with rounded data

// The moving feature touches the fixed one now (up to the rounding of the constructed data).
// Moving into it, the answer must be 0 - within 1e-9 rad, not almost a full turn (the kernels
// take a meeting angle a rounding error below 0 as 0, kAngleSlack); moving away from it, the
// answer is the reference's later crossing (or none).
struct ContactNowStats {
  long into = 0, away = 0, failures = 0, excluded = 0;
};

void check_contact_now(const RotationHit& k, bool moving_in, const rot::Event& ref,
                       ContactNowStats& st, const std::function<std::string()>& where) {
  auto fail = [&](const std::string& what) {
    if (++st.failures <= kMaxReported) ADD_FAILURE() << what << "\n  input: " << where();
  };
  if (has_nan(k)) return fail("NaN in the kernel's result");
  if (moving_in) {
    ++st.into;
    if (!(is_hit(k) && k.angle >= 0.0 && k.angle <= kAgreeAngle))
      fail("contact now, moving in: angle " + describe(k.angle) + ", expected 0");
    return;
  }
  if (ref.degenerate || ref.ambiguous) {
    ++st.excluded;
    return;
  }
  ++st.away;
  const Verdict v = compare_angle(k, ref.hit, ref.angle);
  if (!v.ok) fail("contact now, moving away: " + v.what);
}

// One campaign of contacts that exist now. Point kernels: features at any distance from the
// axis; edge-edge: contact points at ordinary distances or far (edge_near_axis false), or 1e-3
// of the feature size from the axis (true).
void contact_now_campaign(std::uint64_t seed, int cases, bool edge_near_axis,
                          ContactNowStats& plane_st, ContactNowStats& tri_st,
                          ContactNowStats& edge_st) {
  Rng rng(seed);
  for (int i = 0; i < cases; ++i) {
    const double size = rng.log_uniform(0.002, 2.0);
    Reach reach = random_reach(rng);
    const double sense = rng.sign(), max_angle = rng.uniform01() < 0.5 ? kTwoPi : 1e-3;
    const bool points = !edge_near_axis;
    if (edge_near_axis) reach = Reach::kNear;
    if (points && reach == Reach::kNear && rng.uniform01() < 0.5) reach = Reach::kOrdinary;
    const double rp = radius_for(rng, reach, size), phi = rng.uniform(-kPi, kPi);
    const Vec3 p{rp * std::cos(phi), rp * std::sin(phi), size * rng.uniform(-1.0, 1.0)};
    const Vec3 v = unit(velocity(p, sense));
    // A plane through p, crossed clearly (|sine| >= 0.3) into or out of it.
    Vec3 n;
    do n = rng.unit(); while (std::fabs(s3d::kern::dot(n, v)) < 0.3);
    const bool moving_in = s3d::kern::dot(n, v) < 0.0;
    if (points) {
      const double c = s3d::kern::dot(n, p);
      const RotationHit k = rotation_point_plane(p, n, c, sense, max_angle);
      const auto r = rot::brute_force_point_plane(p, n, c, sense, max_angle);
      check_contact_now(k, moving_in, r.event, plane_st, [&] {
        return "p=" + describe(p) + " N=" + describe(n) + " c=" + describe(c) +
               " sense=" + describe(sense) + " max_angle=" + describe(max_angle);
      });
    }
    if (points) {
      // A triangle of that plane around p (p well inside: barycentrics >= 0.1).
      const Vec3 e1 = unit(s3d::kern::cross(n, rng.unit())), e2 = s3d::kern::cross(n, e1);
      const double l1 = rng.uniform(0.1, 0.8), l2 = rng.uniform(0.1, 0.9 - l1);
      const Vec3 c0 = p - (l1 * size) * e1 - (l2 * size) * e2;
      const Vec3 c1 = c0 + size * e1, c2 = c0 + size * e2;  // counter-clockwise about n
      const RotationHit k = rotation_point_triangle(p, c0, c1, c2, sense, max_angle);
      const auto r = rot::brute_force_point_triangle(p, c0, c1, c2, sense, max_angle);
      check_contact_now(k, moving_in, r.event, tri_st, [&] {
        return "p=" + describe(p) + " n0=" + describe(c0) + " n1=" + describe(c1) +
               " n2=" + describe(c2) + " sense=" + describe(sense) +
               " max_angle=" + describe(max_angle);
      });
    }
    if (edge_near_axis || reach != Reach::kNear) {
      // A fixed segment through the moving segment's point at s* now, well inside both.
      Vec3 m10, n10, d;
      do {
        m10 = (size * rng.uniform(0.3, 1.0)) * rng.unit();
        n10 = (size * rng.uniform(0.3, 1.0)) * rng.unit();
        d = s3d::kern::cross(m10, n10);
      } while (std::fabs(s3d::kern::dot(unit(d), v)) < 0.3);
      const double s_star = rng.uniform(0.1, 0.9), t_star = rng.uniform(0.1, 0.9);
      const Vec3 m0 = p - s_star * m10, m1 = m0 + m10;
      const Vec3 n0 = p - t_star * n10, n1 = n0 + n10;
      const Vec3 bn = unit(rng.sign() * d) + 0.3 * rng.unit();
      const bool in = s3d::kern::dot(bn, d) * s3d::kern::dot(v, d) < 0.0;
      const RotationHit k = rotation_edge_edge(m0, m1, n0, n1, bn, sense, max_angle);
      const auto r = rot::brute_force_edge_edge(m0, m1, n0, n1, bn, sense, max_angle);
      check_contact_now(k, in, r.event, edge_st, [&] {
        return "m0=" + describe(m0) + " m1=" + describe(m1) + " n0=" + describe(n0) +
               " n1=" + describe(n1) + " bn=" + describe(bn) + " sense=" + describe(sense) +
               " max_angle=" + describe(max_angle);
      });
    }
  }
}

void expect_contact_now(const char* name, const ContactNowStats& st, long min_each) {
  std::printf("[ now      ] %-32s moving in %5ld, moving away %5ld, excluded %ld, failures %ld\n",
              name, st.into, st.away, st.excluded, st.failures);
  EXPECT_EQ(st.failures, 0) << name;
  EXPECT_GE(st.into, min_each) << name;
  EXPECT_GE(st.away, min_each) << name;
  EXPECT_LE(st.excluded, st.away / 100) << name;
}

TEST(RotationKernels, ContactNowWithRoundedData) {
  ContactNowStats plane_st, tri_st, edge_st;
  contact_now_campaign(0xc0ac7ULL, 6000, false, plane_st, tri_st, edge_st);
  expect_contact_now("point-plane", plane_st, 2000);
  expect_contact_now("point-triangle", tri_st, 2000);
  expect_contact_now("edge-edge (not near the axis)", edge_st, 1500);
}

// Regression (found by this test, fixed with kAngleSlack = 1e-9): an edge-edge contact that exists now, at 1e-3 of the features' size
// from the axis, moving in, is reported about a full turn later (or not at all when max_angle
// < 2 pi) in about a quarter of the cases (562 of 2015 here; 14 of 4000 already at 1e-2). There the computed meeting angle is off by up to ~1e-11 rad
// (about 1e-16 * size / radius / sine, amplified by the quadratic), so it lands below
// -kAngleSlack = -1e-12 and sweep_angle wraps it to 2 pi. The reference's crossing is within
// 1e-12 of 0 in these cases (e.g. -1.3e-13, +4.3e-14, -4.6e-15 rad). The slack would have to
// be relative to the contact's distance from the axis (or "contact now" decided by distance,
// not by angle).
TEST(RotationEdgeEdge, ContactNowNearTheAxis) {
  ContactNowStats plane_st, tri_st, edge_st;
  contact_now_campaign(0xc0ac8ULL, 4000, true, plane_st, tri_st, edge_st);
  expect_contact_now("edge-edge (near the axis)", edge_st, 1500);
}

// Regression (found by this test, fixed by the Newton polish): angle accuracy of edge-edge contacts near the axis. A moving segment
// 1e-3 of its length from the axis (vertical or random direction) turned onto a random fixed
// segment through a point of its path. The reference's conditioning says rounding the inputs
// moves these angles by 1e-12 .. 1e-11 rad; the kernel is off by up to a few 1e-8 rad (about
// 0.4% of the cases beyond 1e-9; at 1e-4 of the length, 2.5e-7 rad and 15%), from the
// cancellation described at edge_edge_verdict. The contact point stays within ~3e-11 of the
// length.
TEST(RotationEdgeEdge, AngleAccuracyNearTheAxis) {
  Rng rng(0xa815ULL);
  long compared = 0, beyond = 0;
  double worst = 0.0;
  for (int i = 0; i < 3000; ++i) {
    const double sense = rng.sign();
    const double rho = 1e-3 * rng.uniform(0.5, 1.5), phi = rng.uniform(-kPi, kPi);
    const Vec3 m0{rho * std::cos(phi), rho * std::sin(phi), rng.uniform(-1.0, 1.0)};
    const Vec3 m10 = rng.uniform01() < 0.5 ? Vec3{0, 0, rng.sign() * rng.uniform(0.5, 1.0)}
                                           : rng.uniform(0.5, 1.0) * rng.unit();
    const double target = rng.uniform(0.0, kTwoPi);
    const Vec3 c = turn(m0 + rng.uniform01() * m10, sense * target);
    const Vec3 n10 = rng.uniform(0.5, 1.0) * rng.unit();
    const Vec3 n0 = c - rng.uniform01() * n10, n1 = n0 + n10;
    const Vec3 d = s3d::kern::cross(turn(m10, sense * target), n10);
    const Vec3 bn = s3d::kern::dot(velocity(c, sense), d) < 0.0 ? d : -d;
    const auto r = rot::brute_force_edge_edge(m0, m0 + m10, n0, n1, bn, sense, kTwoPi);
    if (exclusion(r) || !r.event.hit) continue;
    const RotationHit k = rotation_edge_edge(m0, m0 + m10, n0, n1, bn, sense, kTwoPi);
    ++compared;
    const double err = std::fabs(k.angle - static_cast<double>(r.event.angle));
    worst = std::max(worst, err);
    if (!(err <= kAgreeAngle) && ++beyond <= kMaxReported)
      ADD_FAILURE() << "angle " << describe(k.angle) << " vs reference "
                    << describe(static_cast<double>(r.event.angle)) << " (conditioning "
                    << describe(static_cast<double>(r.conditioning)) << ") for m0=" << describe(m0)
                    << " m1=" << describe(m0 + m10) << " n0=" << describe(n0)
                    << " n1=" << describe(n1) << " bn=" << describe(bn) << " sense=" << sense;
  }
  std::printf(
      "[ near     ] edge-edge near the axis: compared %ld, beyond 1e-9 rad %ld, worst %.3g\n",
      compared, beyond, worst);
  EXPECT_EQ(beyond, 0);
  EXPECT_GE(compared, 2500);
}

// ---------------------------------------------------------------------------------------------
// Exact grazes with rounded intermediates (regressions: found by these tests, fixed with
// kApproachSine = 1e-7)
//
// The hand-built grazes above have data for which the kernels' arithmetic is exact, and pass.
// The grazes below are exact too (integer data, the circle or swept line exactly tangent to the
// fixed feature), but the kernels' intermediates are rounded: rho = hypot(p.x, p.y) is
// irrational, or products exceed 53 bits. One rounding below tangency (cos(alpha) = 1 - 1e-16)
// makes alpha = acos(...) about 1.5e-8 rad, and at that crossing the velocity makes a sine of
// about 1.5e-8 with the surface, far above kApproachSine = 1e-12, so the kernels report a hit
// where the feature only grazes (the shadow rule says it must not stop the rotation). The
// rounding-induced sine scales as sqrt(eps), so a threshold of about 1e-7 (or treating |1 - k|
// within a few eps as tangent) is needed.

// Integer pairs (a, b) with the same a^2 + b^2 (up to 72) but not the same point.
std::vector<std::pair<Vec3, Vec3>> same_radius_pairs() {
  std::vector<std::pair<Vec3, Vec3>> out;
  for (int a = -6; a <= 6; ++a)
    for (int b = -6; b <= 6; ++b)
      for (int c = -6; c <= 6; ++c)
        for (int d = -6; d <= 6; ++d)
          if (a * a + b * b == c * c + d * d && a * a + b * b > 0 && (a != c || b != d))
            out.push_back({Vec3{double(a), double(b), 0}, Vec3{double(c), double(d), 0}});
  return out;
}

TEST(RotationPointPlane, ExactGrazeWithRoundedIntermediatesIsNoHit) {
  // Circle of p = (a, b, 1) against the plane (c, d, e) . x = r + e with r^2 = (a^2 + b^2)
  // (c^2 + d^2): the plane's distance from the axis at z = 1 is exactly rho.
  long cases = 0, hits = 0;
  for (int a = -6; a <= 6; ++a)
    for (int b = -6; b <= 6; ++b)
      for (int c = -6; c <= 6; ++c)
        for (int d = -6; d <= 6; ++d) {
          const long r2 = long(a * a + b * b) * (c * c + d * d);
          const long r = std::lround(std::sqrt(double(r2)));
          if (r2 == 0 || r * r != r2) continue;
          for (const int e : {0, 3})
            for (const double sense : {1.0, -1.0}) {
              const Vec3 p{double(a), double(b), 1.0}, n{double(c), double(d), double(e)};
              const RotationHit k = rotation_point_plane(p, n, double(r + e), sense, kTwoPi);
              ++cases;
              if (is_hit(k) && ++hits <= kMaxReported)
                ADD_FAILURE() << "graze reported as a hit at " << describe(k.angle)
                              << ": p=" << describe(p) << " N=" << describe(n)
                              << " c=" << r + e << " sense=" << sense;
            }
        }
  std::printf("[ graze    ] point-plane exact grazes %ld, reported as hits %ld\n", cases, hits);
  EXPECT_EQ(hits, 0);
}

TEST(RotationPointTriangle, ExactGrazeWithRoundedIntermediatesIsNoHit) {
  // p = (a, b, 0) and T = (c, d, 0) with |p| = |T|: the plane N . x = |T|^2 with N = T touches
  // p's circle at T, the centroid of the face T + (-d, c, -1), T + (d, -c, -1), T + (0, 0, 2).
  long cases = 0, hits = 0;
  for (const auto& [p, t] : same_radius_pairs()) {
    const Vec3 c0 = t + Vec3{-t.y, t.x, -1}, c1 = t + Vec3{t.y, -t.x, -1}, c2 = t + Vec3{0, 0, 2};
    for (const bool flip : {false, true})
      for (const double sense : {1.0, -1.0}) {
        const RotationHit k = flip ? rotation_point_triangle(p, c0, c2, c1, sense, kTwoPi)
                                   : rotation_point_triangle(p, c0, c1, c2, sense, kTwoPi);
        ++cases;
        if (is_hit(k) && ++hits <= kMaxReported)
          ADD_FAILURE() << "graze reported as a hit at " << describe(k.angle) << ": p="
                        << describe(p) << " touching point " << describe(t)
                        << (flip ? " (outward away from the axis)" : " (outward towards it)")
                        << " sense=" << sense;
      }
  }
  std::printf("[ graze    ] point-triangle exact grazes %ld, reported as hits %ld\n", cases, hits);
  EXPECT_EQ(hits, 0);
}

TEST(RotationEdgeEdge, ExactGrazeWithRoundedIntermediatesIsNoHit) {
  // A vertical moving segment at P = (a, b) (integers near 2^30, scaled by 2^-30: exact dyadic
  // data) sweeps the cylinder |x| = |P|; the fixed segment from T - (-a, b) to T + (-a, b) with
  // T = (b, a) touches it at T (|T| = |P|, T . (-a, b) = 0). The radius quadratic's products
  // need more than 53 bits, so its discriminant is rounded.
  Rng rng(0x9a2eULL);
  long cases = 0, hits = 0;
  for (int i = 0; i < 2000; ++i) {
    const double a = std::floor(rng.uniform(0x1p29, 0x1p30)),
                 b = std::floor(rng.uniform(0x1p28, 0x1p30));
    const double sc = 0x1p-30;
    const Vec3 m0{a * sc, b * sc, -1}, m1{a * sc, b * sc, 1};
    const Vec3 n0{(b + a) * sc, (a - b) * sc, 0}, n1{(b - a) * sc, (a + b) * sc, 0};
    for (const Vec3 bn : {Vec3{b, a, 0}, Vec3{-b, -a, 0}})
      for (const double sense : {1.0, -1.0}) {
        const RotationHit k = rotation_edge_edge(m0, m1, n0, n1, bn, sense, kTwoPi);
        ++cases;
        if (is_hit(k) && ++hits <= kMaxReported)
          ADD_FAILURE() << "graze reported as a hit at " << describe(k.angle) << " (s "
                        << describe(k.s) << ", t " << describe(k.t) << "): m0=" << describe(m0)
                        << " m1=" << describe(m1) << " n0=" << describe(n0)
                        << " n1=" << describe(n1) << " bn=" << describe(bn) << " sense=" << sense;
      }
  }
  std::printf("[ graze    ] edge-edge exact grazes %ld, reported as hits %ld\n", cases, hits);
  EXPECT_EQ(hits, 0);
}

// ---------------------------------------------------------------------------------------------
// Both edges in one plane z = const (regression: found by this test, fixed with the in-plane
// normals)
//
// rotation_edge_edge solves this case as circle-segment intersections, but then orients the
// shadow-rule normal as d = (turned m10) x n10, which for two edges in a plane z = const is
// parallel to z, perpendicular to every velocity: v . d = 0 and the contact is always rejected
// as a graze. The branch can never report a hit (unless the edges are parallel at contact).
// The in-plane normal (across the fixed edge for an end of the moving one, across the moving
// edge for an end of the fixed one) gives the answers below.
TEST(RotationEdgeEdge, BothInOnePlaneZConst) {
  // Fixed end (1.5, 2, 0) (radius 5/2, at angle A43) meets the radial moving edge (2..3, 0, 0)
  // at s = 1/2 after A43. The moving end at radius 3 would reach the fixed edge x = 3/2 only at
  // pi/3, and the other ends never. Velocity at the contact (-2, 3/2, 0); every in-plane normal
  // oriented by bn = (1, -1, 0) ((0.8, -0.6) across the moving edge, (1, 0) across the fixed
  // one) makes it an approach.
  const RotationHit k1 =
      rotation_edge_edge({2, 0, 0}, {3, 0, 0}, {1.5, 4, 0}, {1.5, 2, 0}, {1, -1, 0}, 1, kTwoPi);
  expect_answer(k1, true, kA43, 0.5, 1.0, "fixed end against the moving edge");
  // Moving end (5, 0, 0) -> (3, 4, 0) after A43 meets the fixed edge (3.9, 3.4)-(0, 6) inside it
  // (t = 3/13). That edge is inside the circle r = 5 only between (3, 4) and (2.54, 4.31), at
  // larger angles; its ends are beyond r = 5. Normal across it oriented by bn: (-2, -3, 0),
  // velocity (-4, 3, 0): v . d = -1 < 0, an approach.
  const RotationHit k2 =
      rotation_edge_edge({1, 0, 0}, {5, 0, 0}, {3.9, 3.4, 0}, {0, 6, 0}, {-2, -3, 0}, 1, kTwoPi);
  expect_answer(k2, true, kA43, 1.0, 3.0 / 13.0, "moving end against the fixed edge");
}


// ---------------------------------------------------------------------------------------------
// Batched twins: the same answer as the scalar kernel on every lane, bit for bit.
//
// The filter pass of a batched kernel decides without trigonometry which lanes the scalar kernel
// certainly misses; a wrong margin there would silently drop a contact (grains turning into each
// other) in exactly the cases these campaigns are built to reach: contacts on edges and corners,
// near tangency, near the axis and far from it, flat and vertical features, max_angle cutting a
// contact off. So every random and hand-built case runs through the batch, in blocks of 64 lanes
// of mixed cases (the vectorised loop and its tail), with the block's sense and max_angle taken
// from one case and also set right at and next to each lane's own answer. Any difference fails.

// Lanes of point-triangle pairs (12 columns) or edge-edge pairs (15 columns).
template <int Columns>
struct TestLanes {
  std::vector<double> col[Columns];
  void push(std::initializer_list<Vec3> points) {
    int c = 0;
    for (const Vec3& v : points) {
      col[c++].push_back(v.x);
      col[c++].push_back(v.y);
      col[c++].push_back(v.z);
    }
  }
  std::size_t size() const { return col[0].size(); }
  Vec3 at(int first_column, std::size_t i) const {
    return {col[first_column][i], col[first_column + 1][i], col[first_column + 2][i]};
  }
};

s3d::kern::PointTriangleLanes view(const TestLanes<12>& l) {
  return {l.col[0].data(), l.col[1].data(), l.col[2].data(),  l.col[3].data(),
          l.col[4].data(), l.col[5].data(), l.col[6].data(),  l.col[7].data(),
          l.col[8].data(), l.col[9].data(), l.col[10].data(), l.col[11].data()};
}
s3d::kern::EdgeEdgeLanes view(const TestLanes<15>& l) {
  return {l.col[0].data(),  l.col[1].data(),  l.col[2].data(),  l.col[3].data(),  l.col[4].data(),
          l.col[5].data(),  l.col[6].data(),  l.col[7].data(),  l.col[8].data(),  l.col[9].data(),
          l.col[10].data(), l.col[11].data(), l.col[12].data(), l.col[13].data(), l.col[14].data()};
}

double scalar_angle(const TestLanes<12>& l, std::size_t i, double sense, double max_angle) {
  return rotation_point_triangle(l.at(0, i), l.at(3, i), l.at(6, i), l.at(9, i), sense, max_angle).angle;
}
double scalar_angle(const TestLanes<15>& l, std::size_t i, double sense, double max_angle) {
  return rotation_edge_edge(l.at(0, i), l.at(3, i), l.at(6, i), l.at(9, i), l.at(12, i), sense, max_angle).angle;
}

// The instruction sets this CPU runs: the batched loops are compiled for each (simd_isa.h), and
// each must give the scalar kernel's answers.
std::vector<s3d::kern::Isa> isas() {
  std::vector<s3d::kern::Isa> v;
  for (const s3d::kern::Isa isa : s3d::kern::kAllIsas)
    if (s3d::kern::cpu_has(isa)) v.push_back(isa);
  return v;
}
s3d::kern::Isa g_isa = s3d::kern::Isa::baseline;  // the one under test

void run_batch(const TestLanes<12>& l, std::size_t n, double sense, double max_angle, double* angle, double* keep) {
  s3d::kern::rotation_point_triangle_batch(view(l), n, sense, max_angle, angle, keep, g_isa);
}
void run_batch(const TestLanes<15>& l, std::size_t n, double sense, double max_angle, double* angle, double* keep) {
  s3d::kern::rotation_edge_edge_batch(view(l), n, sense, max_angle, angle, keep, g_isa);
}
s3d::kern::BatchFirst run_first(const TestLanes<12>& l, std::size_t n, double sense, double max_angle, double* keep) {
  return s3d::kern::rotation_point_triangle_first(view(l), n, sense, max_angle, keep, g_isa);
}
s3d::kern::BatchFirst run_first(const TestLanes<15>& l, std::size_t n, double sense, double max_angle, double* keep) {
  return s3d::kern::rotation_edge_edge_first(view(l), n, sense, max_angle, keep, g_isa);
}

struct BatchStats {
  long lanes = 0, hits = 0, filtered = 0, mismatches = 0;
};

bool same_angle(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

// One block: every lane's batched answer against the scalar kernel's, and the first contact
// against the smallest scalar answer (lowest lane among equals).
template <int Columns>
void check_block(const TestLanes<Columns>& l, double sense, double max_angle, BatchStats& st, const char* what) {
  const std::size_t n = l.size();
  std::vector<double> angle(n), keep(n);
  run_batch(l, n, sense, max_angle, angle.data(), keep.data());
  double best = kNoAngle;
  std::size_t best_lane = s3d::kern::kNoLane;
  for (std::size_t i = 0; i < n; ++i) {
    const double want = scalar_angle(l, i, sense, max_angle);
    ++st.lanes;
    if (want != kNoAngle) ++st.hits;
    if (keep[i] == 0.0) ++st.filtered;
    if (keep[i] == 0.0 && want != kNoAngle && ++st.mismatches <= kMaxReported) {
      std::string lane;
      for (int c = 0; c < Columns; c += 3) lane += describe(l.at(c, i)) + " ";
      ADD_FAILURE() << what << ": the filter dropped a hit at " << describe(want) << " (sense "
                    << describe(sense) << ", max_angle " << describe(max_angle) << "): " << lane;
    } else if (!same_angle(angle[i], want) && ++st.mismatches <= kMaxReported) {
      ADD_FAILURE() << what << ": lane " << i << " batched " << describe(angle[i]) << ", scalar " << describe(want);
    }
    if (want < best) {
      best = want;
      best_lane = i;
    }
  }
  const s3d::kern::BatchFirst first = run_first(l, n, sense, max_angle, keep.data());
  if ((!same_angle(first.angle, best) || first.lane != best_lane) && ++st.mismatches <= kMaxReported)
    ADD_FAILURE() << what << ": first contact " << describe(first.angle) << " in lane " << first.lane
                  << ", scalar minimum " << describe(best) << " in lane " << best_lane;
}

// Blocks of 64 lanes from consecutive cases (the last one shorter: the vectorised loop's tail);
// each block is run with the sense and max_angle of each of its first cases, then with max_angle
// at, just below and just above the answers the scalar kernel gives.
template <int Columns>
void check_blocks(const TestLanes<Columns>& all, const std::vector<double>& senses,
                  const std::vector<double>& max_angles, BatchStats& st, const char* what) {
  constexpr std::size_t kBlock = 64;
  for (std::size_t b = 0; b < all.size(); b += kBlock) {
    TestLanes<Columns> block;
    const std::size_t end = std::min(all.size(), b + kBlock - (b / kBlock) % 3);  // vary the width
    for (std::size_t i = b; i < end; ++i)
      for (int c = 0; c < Columns; ++c) block.col[c].push_back(all.col[c][i]);
    for (std::size_t k = b; k < std::min(end, b + 2); ++k) {
      check_block(block, senses[k], max_angles[k], st, what);
      // At and around the answers: the filter's turn test decides right at max_angle there.
      for (std::size_t i = 0; i < block.size() && i < 8; ++i) {
        const double a = scalar_angle(block, i, senses[k], kTwoPi);
        if (a == kNoAngle || !(a > 0.0)) continue;
        for (double m : {a, std::nextafter(a, 0.0), std::nextafter(a, 10.0), a * (1.0 - 1e-9), a * (1.0 + 1e-9)})
          check_block(block, senses[k], m, st, what);
      }
    }
  }
}

void report_batch(const char* name, const BatchStats& st) {
  std::printf("[ batch    ] %-30s lanes %8ld  scalar hits %7ld  filtered out %8ld  mismatches %ld\n", name,
              st.lanes, st.hits, st.filtered, st.mismatches);
}

// Random inputs, and the same inputs nudged by a few ulps and by 1e-12..1e-7 of their size
// (contacts right at feature boundaries and tangency, where the margins matter).
Vec3 nudged(Rng& rng, Vec3 v, double size, double rel) {
  return v + (rel * size) * rng.unit();
}

TEST(RotationBatch, PointTriangleEqualsScalarOnTheCampaignCases) {
  Rng rng(0xba7c4ULL);
  TestLanes<12> lanes, moved;
  std::vector<double> senses, max_angles;
  for (int i = 0; i < 60000; ++i) {
    const PointTriangleInput in = random_point_triangle(rng);
    lanes.push({in.p, in.n0, in.n1, in.n2});
    const double size = scale_of({in.n0, in.n1, in.n2, in.p});
    const double rel = rng.log_uniform(1e-16, 1e-7);
    moved.push({nudged(rng, in.p, size, rel), in.n0, nudged(rng, in.n1, size, rel), in.n2});
    senses.push_back(in.sense);
    max_angles.push_back(in.max_angle);
  }
  BatchStats st;
  for (const s3d::kern::Isa isa : isas()) {
    g_isa = isa;
    check_blocks(lanes, senses, max_angles, st, "point-triangle");
    check_blocks(moved, senses, max_angles, st, "point-triangle (nudged)");
  }
  report_batch("point-triangle campaign", st);
  EXPECT_EQ(st.mismatches, 0);
  // The comparison means something only if there are hits to drop and misses to filter.
  EXPECT_GE(st.hits, st.lanes / 10);
  EXPECT_GE(st.filtered, st.lanes / 4);
}

TEST(RotationBatch, EdgeEdgeEqualsScalarOnTheCampaignCases) {
  Rng rng(0xba7ceeULL);
  TestLanes<15> lanes, moved;
  std::vector<double> senses, max_angles;
  for (int i = 0; i < 60000; ++i) {
    const EdgeEdgeInput in = random_edge_edge(rng);
    lanes.push({in.m0, in.m1, in.n0, in.n1, in.bn});
    const double size = scale_of({in.m0, in.m1, in.n0, in.n1});
    const double rel = rng.log_uniform(1e-16, 1e-7);
    moved.push({nudged(rng, in.m0, size, rel), in.m1, in.n0, nudged(rng, in.n1, size, rel), in.bn});
    senses.push_back(in.sense);
    max_angles.push_back(in.max_angle);
  }
  BatchStats st;
  for (const s3d::kern::Isa isa : isas()) {
    g_isa = isa;
    check_blocks(lanes, senses, max_angles, st, "edge-edge");
    check_blocks(moved, senses, max_angles, st, "edge-edge (nudged)");
  }
  report_batch("edge-edge campaign", st);
  EXPECT_EQ(st.mismatches, 0);
  EXPECT_GE(st.hits, st.lanes / 10);
  EXPECT_GE(st.filtered, st.lanes / 4);
}

// The hand-built degenerate cases (A = 0, tangency, n20z = 0, parallel and equal-distance lines,
// contacts on edges, corners and segment ends, edges in one plane z = const, points on the axis,
// contacts that exist now, max_angle cutting a contact off), at every scale and mirrored, each
// in a block padded with inert lanes (zeros) and with random other cases.
TEST(RotationBatch, EqualsScalarOnTheHandBuiltCases) {
  Rng rng(0xba7c4bULL);
  BatchStats st;
  for (const TriangleCase& c : triangle_cases())
    for (const Scaling& sc : kScalings)
      for (const bool mirrored : {false, true}) {
        const double f = sc.factor;
        Vec3 p = f * c.p, n0 = f * c.n0, n1 = f * c.n1, n2 = f * c.n2;
        double sense = c.sense;
        if (mirrored) {
          p = mirror(p);
          n0 = mirror(n0);
          std::swap(n1, n2);
          n1 = mirror(n1);
          n2 = mirror(n2);
          sense = -sense;
        }
        TestLanes<12> block;
        block.push({p, n0, n1, n2});
        for (int k = 0; k < 5; ++k) block.push({{}, {}, {}, {}});  // inert
        for (int k = 0; k < 10; ++k) {
          const PointTriangleInput in = random_point_triangle(rng);
          block.push({in.p, in.n0, in.n1, in.n2});
        }
        block.push({p, n0, n1, n2});  // the case again, in the tail
        for (const s3d::kern::Isa isa : isas()) {
          g_isa = isa;
          check_block(block, sense, c.max_angle, st, c.name);
          check_block(block, sense, kTwoPi, st, c.name);
        }
      }
  for (const EdgeCase& c : edge_cases())
    for (const Scaling& sc : kScalings)
      for (const bool mirrored : {false, true}) {
        const double f = sc.factor;
        Vec3 m0 = f * c.m0, m1 = f * c.m1, n0 = f * c.n0, n1 = f * c.n1, bn = c.bn;
        double sense = c.sense;
        if (mirrored) {
          m0 = mirror(m0);
          m1 = mirror(m1);
          n0 = mirror(n0);
          n1 = mirror(n1);
          bn = mirror(bn);
          sense = -sense;
        }
        TestLanes<15> block;
        block.push({m0, m1, n0, n1, bn});
        for (int k = 0; k < 5; ++k) block.push({{}, {}, {}, {}, {}});  // inert
        for (int k = 0; k < 10; ++k) {
          const EdgeEdgeInput in = random_edge_edge(rng);
          block.push({in.m0, in.m1, in.n0, in.n1, in.bn});
        }
        block.push({m0, m1, n0, n1, bn});
        for (const s3d::kern::Isa isa : isas()) {
          g_isa = isa;
          check_block(block, sense, c.max_angle, st, c.name);
          check_block(block, sense, kTwoPi, st, c.name);
        }
      }
  report_batch("hand-built cases", st);
  EXPECT_EQ(st.mismatches, 0);
}

// Padding lanes are inert: the filter drops them and they never hit, whatever the block.
TEST(RotationBatch, ZeroLanesAreInert) {
  TestLanes<12> pt;
  TestLanes<15> ee;
  for (int k = 0; k < 8; ++k) {
    pt.push({{}, {}, {}, {}});
    ee.push({{}, {}, {}, {}, {}});
  }
  double keep[8], angle[8];
  for (const s3d::kern::Isa isa : isas())
  for (const double sense : {1.0, -1.0})
    for (const double max_angle : {1e-9, 1.0, kPi, kTwoPi}) {
      g_isa = isa;
      run_batch(pt, 8, sense, max_angle, angle, keep);
      for (int i = 0; i < 8; ++i) {
        EXPECT_EQ(keep[i], 0.0);
        EXPECT_EQ(angle[i], kNoAngle);
      }
      run_batch(ee, 8, sense, max_angle, angle, keep);
      for (int i = 0; i < 8; ++i) {
        EXPECT_EQ(keep[i], 0.0);
        EXPECT_EQ(angle[i], kNoAngle);
      }
    }
}

}  // namespace

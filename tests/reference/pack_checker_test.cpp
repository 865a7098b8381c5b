// Tests for the independent pack checker and its building blocks:
//   tests/reference/exact_predicates.h       exact orient2d / orient3d
//   tests/reference/triangle_intersection.h  exact triangle-triangle intersection, distances
//   tests/reference/pack_checker.h           interpenetration, resting contacts, support polygon
//
// Why these tests: the checker is what later tests will trust to say "this pack is valid", so
// its own answers must be right exactly where packs live - on the boundary between touching and
// overlapping. The predicates are checked on inputs built so that the exact sign is known by
// construction (points exactly on a plane with dyadic coordinates, then moved by single ulps)
// and where a plain double evaluation provably gets signs wrong. The intersection test is
// checked on hand-built touching configurations whose answers follow from the construction, and
// against an independent double-precision interval test on random, well-conditioned pairs. The
// distance is checked against brute-force sampling. The pack checks run on hand-built packs of
// icosahedra whose contacts are known, including a periodic image overlap. A last test measures
// the cost on a synthetic pack of about 2,000 80-triangle grains.

#include "tests/reference/pack_checker.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <numbers>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "kernels/vec3.h"
#include "settle3d/pack.h"
#include "tests/reference/exact_predicates.h"
#include "tests/reference/triangle_intersection.h"

namespace {

using s3d::kern::Vec3;
using s3d::ref::Triangle;
namespace exact = s3d::ref::exact;

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

// Uniform doubles from raw 64-bit draws (53 random bits), independent of the standard library's
// distribution implementation.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  double uniform01() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform01(); }
  int below(int n) { return static_cast<int>(uniform01() * n); }
  Vec3 in_cube() { return {uniform01(), uniform01(), uniform01()}; }
  Vec3 unit_vector() {
    for (;;) {
      const Vec3 v{uniform(-1, 1), uniform(-1, 1), uniform(-1, 1)};
      const double n = s3d::kern::norm(v);
      if (n > 0.1 && n <= 1.0) return (1.0 / n) * v;
    }
  }

 private:
  std::mt19937_64 engine_;
};

int sign(double x) { return (x > 0.0) - (x < 0.0); }

// The textbook evaluation the exact predicates replace: ((b - a) x (c - a)) . (d - a) in double.
int naive_orient3d(Vec3 a, Vec3 b, Vec3 c, Vec3 d) {
  return sign(s3d::kern::dot(s3d::kern::cross(b - a, c - a), d - a));
}
int naive_orient2d(double au, double av, double bu, double bv, double cu, double cv) {
  return sign((bu - au) * (cv - av) - (bv - av) * (cu - au));
}

struct Mesh {
  std::vector<Vec3> v;
  std::vector<std::array<std::uint32_t, 3>> t;
};

// The regular icosahedron with circumradius 1. Faces are found as the vertex triples that are
// pairwise one edge apart and oriented counterclockwise from outside (normal along the centroid),
// so nothing about the face list is typed in by hand.
Mesh icosahedron() {
  const double phi = (1.0 + std::sqrt(5.0)) / 2.0;
  const double s = 1.0 / std::sqrt(1.0 + phi * phi);
  Mesh m;
  for (const double a : {-1.0, 1.0}) {
    for (const double b : {-phi, phi}) {
      m.v.push_back({0.0, a * s, b * s});
      m.v.push_back({a * s, b * s, 0.0});
      m.v.push_back({b * s, 0.0, a * s});
    }
  }
  const double edge2 = 4.0 * s * s;
  auto adjacent = [&](std::uint32_t i, std::uint32_t j) {
    return std::fabs(s3d::kern::norm2(m.v[i] - m.v[j]) - edge2) < 1e-9;
  };
  for (std::uint32_t i = 0; i < 12; ++i) {
    for (std::uint32_t j = i + 1; j < 12; ++j) {
      for (std::uint32_t k = j + 1; k < 12; ++k) {
        if (!adjacent(i, j) || !adjacent(j, k) || !adjacent(i, k)) continue;
        const Vec3 n = s3d::kern::cross(m.v[j] - m.v[i], m.v[k] - m.v[i]);
        if (s3d::kern::dot(n, m.v[i] + m.v[j] + m.v[k]) > 0.0) {
          m.t.push_back({i, j, k});
        } else {
          m.t.push_back({i, k, j});
        }
      }
    }
  }
  return m;
}

// One loop-free subdivision step (each triangle into four), new vertices pushed to the unit
// sphere: 20 -> 80 triangles, 12 -> 42 vertices. Orientation is inherited.
Mesh refine(const Mesh& in) {
  Mesh m;
  m.v = in.v;
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
  auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
    const auto key = std::minmax(a, b);
    const auto it = mid.find(key);
    if (it != mid.end()) return it->second;
    m.v.push_back(s3d::kern::normalized(m.v[a] + m.v[b]));
    const auto id = static_cast<std::uint32_t>(m.v.size() - 1);
    mid.emplace(key, id);
    return id;
  };
  for (const auto& t : in.t) {
    const std::uint32_t ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]),
                        ca = midpoint(t[2], t[0]);
    m.t.push_back({t[0], ab, ca});
    m.t.push_back({ab, t[1], bc});
    m.t.push_back({ca, bc, t[2]});
    m.t.push_back({ab, bc, ca});
  }
  return m;
}

struct Mat3 {
  std::array<Vec3, 3> r{Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, 0, 1}};  // rows
  Vec3 operator*(const Vec3& v) const {
    return {s3d::kern::dot(r[0], v), s3d::kern::dot(r[1], v), s3d::kern::dot(r[2], v)};
  }
};

// Rotation by `angle` about the unit axis k (Rodrigues).
Mat3 axis_angle(Vec3 k, double angle) {
  const double c = std::cos(angle), s = std::sin(angle), t = 1.0 - c;
  Mat3 m;
  m.r[0] = {t * k.x * k.x + c, t * k.x * k.y - s * k.z, t * k.x * k.z + s * k.y};
  m.r[1] = {t * k.x * k.y + s * k.z, t * k.y * k.y + c, t * k.y * k.z - s * k.x};
  m.r[2] = {t * k.x * k.z - s * k.y, t * k.y * k.z + s * k.x, t * k.z * k.z + c};
  return m;
}

// A rotation taking the unit vector u to the unit vector w (u != -w).
Mat3 rotation_between(Vec3 u, Vec3 w) {
  const Vec3 axis = s3d::kern::cross(u, w);
  const double sn = s3d::kern::norm(axis), cs = s3d::kern::dot(u, w);
  if (sn < 1e-15) return Mat3{};
  return axis_angle((1.0 / sn) * axis, std::atan2(sn, cs));
}

Mat3 operator*(const Mat3& a, const Mat3& b) {
  Mat3 m;
  for (int i = 0; i < 3; ++i) {
    const Vec3 col_x{b.r[0].x, b.r[1].x, b.r[2].x};
    const Vec3 col_y{b.r[0].y, b.r[1].y, b.r[2].y};
    const Vec3 col_z{b.r[0].z, b.r[1].z, b.r[2].z};
    m.r[i] = {s3d::kern::dot(a.r[i], col_x), s3d::kern::dot(a.r[i], col_y),
              s3d::kern::dot(a.r[i], col_z)};
  }
  return m;
}

std::vector<Vec3> placed(const Mesh& m, const Mat3& rot, Vec3 at, double scale = 1.0) {
  std::vector<Vec3> out;
  out.reserve(m.v.size());
  for (const Vec3& p : m.v) out.push_back(at + scale * (rot * p));
  return out;
}

double min_y(const std::vector<Vec3>& v) {
  double y = INFINITY;
  for (const Vec3& p : v) y = std::min(y, p.y);
  return y;
}

// A Pack as the checker sees it: shared triangles, grain-major vertices, the box and sides.
s3d::Pack make_pack(const Mesh& topology, const std::vector<std::vector<Vec3>>& grains,
                    std::array<double, 3> origin, std::array<double, 3> size,
                    s3d::SidesMode sides = s3d::SidesMode::wall) {
  s3d::Pack p;
  p.scene.box_origin = origin;
  p.scene.box_size = size;
  p.scene.sides = sides;
  p.shapes = {{static_cast<std::uint32_t>(topology.v.size()), topology.t}};
  p.grains.resize(grains.size());
  p.index_vertices();
  for (const auto& g : grains) {
    for (const Vec3& v : g) {
      p.vertices.push_back(v.x);
      p.vertices.push_back(v.y);
      p.vertices.push_back(v.z);
    }
  }
  return p;
}

// Whether p lies on triangle t within `tol` (least-squares barycentrics, independent of the
// closest-point code under test).
bool on_triangle(Vec3 p, const Triangle& t, double tol) {
  const Vec3 e1 = t.b - t.a, e2 = t.c - t.a, d = p - t.a;
  const double a11 = s3d::kern::dot(e1, e1), a12 = s3d::kern::dot(e1, e2),
               a22 = s3d::kern::dot(e2, e2);
  const double b1 = s3d::kern::dot(e1, d), b2 = s3d::kern::dot(e2, d);
  const double det = a11 * a22 - a12 * a12;
  const double u = (b1 * a22 - b2 * a12) / det, w = (a11 * b2 - a12 * b1) / det;
  const Vec3 q = t.a + u * e1 + w * e2;
  const double scale = std::sqrt(std::max(a11, a22));
  return s3d::kern::norm(p - q) <= tol && u >= -tol / scale && w >= -tol / scale &&
         u + w <= 1.0 + tol / scale;
}

// ---------------------------------------------------------------------------------------------
// Exact predicates
// ---------------------------------------------------------------------------------------------

TEST(ExactPredicates, Orient3dConventionAndSymmetry) {
  const Vec3 o{0, 0, 0}, x{1, 0, 0}, y{0, 1, 0}, z{0, 0, 1};
  // d on the side the counterclockwise normal of (a, b, c) points to: +1.
  EXPECT_EQ(exact::orient3d(o, x, y, z), 1);
  EXPECT_EQ(exact::orient3d(o, y, x, z), -1);
  EXPECT_EQ(exact::orient3d(o, x, y, Vec3{0.3, 0.7, 0.0}), 0);
  EXPECT_EQ(exact::orient3d_exact(o, x, y, z), 1);
  EXPECT_EQ(exact::orient3d_exact(o, y, x, z), -1);
  EXPECT_EQ(exact::orient3d_exact(o, x, y, Vec3{0.3, 0.7, 0.0}), 0);
  EXPECT_EQ(exact::orient3d_raw_products(o, x, y, z), 1);
  EXPECT_EQ(exact::orient3d_raw_products(o, y, x, z), -1);
  EXPECT_EQ(exact::orient3d_raw_products(o, x, y, Vec3{0.3, 0.7, 0.0}), 0);
  EXPECT_EQ(exact::orient2d(0, 0, 1, 0, 0, 1), 1);
  EXPECT_EQ(exact::orient2d(0, 0, 0, 1, 1, 0), -1);
  EXPECT_EQ(exact::orient2d(0, 0, 1, 1, 3, 3), 0);
  EXPECT_EQ(exact::orient2d_exact(0, 0, 1, 0, 0, 1), 1);

  // The filter and the exact path agree on random inputs, and the sign flips under odd
  // permutations.
  Rng rng(11);
  for (int n = 0; n < 20000; ++n) {
    const Vec3 a = rng.in_cube(), b = rng.in_cube(), c = rng.in_cube(), d = rng.in_cube();
    const int s = exact::orient3d(a, b, c, d);
    ASSERT_EQ(s, exact::orient3d_exact(a, b, c, d));
    ASSERT_EQ(s, exact::orient3d_raw_products(a, b, c, d));
    ASSERT_EQ(s, naive_orient3d(a, b, c, d));  // well-conditioned: naive is right too
    ASSERT_EQ(s, exact::orient3d(b, c, a, d));
    ASSERT_EQ(-s, exact::orient3d(b, a, c, d));
    ASSERT_EQ(-s, exact::orient3d(a, b, d, c));
  }
}

// Plane x + y + z = 1.5 through far points a, b, c (small dyadic coordinates, so the normal
// (b - a) x (c - a) = -1170 (1, 1, 1) is exact). d starts on the plane at (0.5, 0.5, 0.5) and
// moves by i, j, k units of 2^-53 (all representable: spacing 2^-53 above 0.5, 2^-54 below).
// The triple product is linear in d, so its exact value is -1170 (i + j + k) 2^-53: the sign is
// -sign(i + j + k), known without any arithmetic. The naive form rounds d - a (spacing 2^-49 at
// 12) and loses the perturbation entirely.
TEST(ExactPredicates, Orient3dUlpPerturbationsOffAPlane) {
  const Vec3 a{12.0, -10.5, 0.0}, b{-24.0, 0.0, 25.5}, c{0.0, 25.5, -24.0};
  const Vec3 n = s3d::kern::cross(b - a, c - a);
  ASSERT_EQ(n.x, -1170.0);
  ASSERT_EQ(n.y, -1170.0);
  ASSERT_EQ(n.z, -1170.0);
  const double u = 0x1.0p-53;
  int naive_wrong = 0, cases = 0;
  for (const double scale : {1.0, 0x1.0p-30, 0x1.0p+40}) {  // powers of two: exact scalings
    for (int i = -6; i <= 6; ++i) {
      for (int j = -6; j <= 6; ++j) {
        for (int k = -6; k <= 6; ++k) {
          const Vec3 d{0.5 + i * u, 0.5 + j * u, 0.5 + k * u};
          const int expected = -sign(i + j + k);
          const Vec3 as = scale * a, bs = scale * b, cs = scale * c, ds = scale * d;
          ASSERT_EQ(exact::orient3d(as, bs, cs, ds), expected) << i << ' ' << j << ' ' << k;
          ASSERT_EQ(exact::orient3d_exact(as, bs, cs, ds), expected);
          ASSERT_EQ(exact::orient3d_raw_products(as, bs, cs, ds), expected);
          ASSERT_EQ(exact::orient3d(bs, cs, as, ds), expected);  // cyclic: same sign
          ASSERT_EQ(exact::orient3d(ds, as, cs, bs), expected);  // even permutation
          ASSERT_EQ(exact::orient3d(bs, as, cs, ds), -expected);
          naive_wrong += naive_orient3d(as, bs, cs, ds) != expected;
          ++cases;
        }
      }
    }
  }
  // The inputs really are hard: the textbook formula fails on a large share of them.
  EXPECT_GT(naive_wrong, cases / 4) << naive_wrong << " of " << cases;
}

// Exactly coplanar quadruples on z = 0.375 x - 1.25 y + 3.0625 with x, y multiples of 2^-20 in
// [-8, 8]: every coordinate and the plane equation are exact in double, so orient3d must be 0.
// Then d.z moves one ulp up or down: the exact value is n_z * ulp with n_z the z-component of
// (b - a) x (c - a), itself exact here (differences of 24-bit dyadics, 48-bit products).
TEST(ExactPredicates, Orient3dExactlyCoplanarDyadicAndOneUlpOff) {
  Rng rng(12);
  auto on_plane = [&]() {
    const double x = std::ldexp(static_cast<double>(rng.below(1 << 24) - (1 << 23)), -20);
    const double y = std::ldexp(static_cast<double>(rng.below(1 << 24) - (1 << 23)), -20);
    return Vec3{x, y, 0.375 * x - 1.25 * y + 3.0625};
  };
  int naive_wrong = 0, cases = 0;
  for (int n = 0; n < 20000; ++n) {
    const Vec3 a = on_plane(), b = on_plane(), c = on_plane(), d = on_plane();
    ASSERT_EQ(exact::orient3d(a, b, c, d), 0);
    ASSERT_EQ(exact::orient3d_exact(a, b, c, d), 0);
    ASSERT_EQ(exact::orient3d_raw_products(a, b, c, d), 0);
    naive_wrong += naive_orient3d(a, b, c, d) != 0;
    ++cases;
    const double nz = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    if (nz == 0.0) continue;
    for (const double dir : {-INFINITY, INFINITY}) {
      const Vec3 dd{d.x, d.y, std::nextafter(d.z, dir)};
      const int expected = sign(nz) * sign(dir);
      ASSERT_EQ(exact::orient3d(a, b, c, dd), expected);
      ASSERT_EQ(exact::orient3d_exact(a, b, c, dd), expected);
      ASSERT_EQ(exact::orient3d_raw_products(a, b, c, dd), expected);
      naive_wrong += naive_orient3d(a, b, c, dd) != expected;
      ++cases;
    }
  }
  EXPECT_GT(naive_wrong, cases / 100) << naive_wrong << " of " << cases;
}

// Shewchuk's orient2d example: a = (0.5 + i 2^-53, 0.5 + j 2^-53) against the line through
// b = (12, 12) and c = (24, 24). Exactly, orient2d(b, c, a) = (c - b) x (a - b) = 12 (a_y - a_x),
// and orient2d is invariant under cyclic shifts: the sign is sign(j - i).
TEST(ExactPredicates, Orient2dNearTheDiagonal) {
  const double u = 0x1.0p-53;
  int naive_wrong = 0, cases = 0;
  for (int i = 0; i < 128; ++i) {
    for (int j = 0; j < 128; ++j) {
      const double ax = 0.5 + i * u, ay = 0.5 + j * u;
      const int expected = sign(static_cast<double>(j - i));
      ASSERT_EQ(exact::orient2d(ax, ay, 12, 12, 24, 24), expected) << i << ' ' << j;
      ASSERT_EQ(exact::orient2d(12, 12, 24, 24, ax, ay), expected);
      ASSERT_EQ(exact::orient2d(24, 24, 12, 12, ax, ay), -expected);
      ASSERT_EQ(exact::orient2d_exact(ax, ay, 12, 12, 24, 24), expected);
      naive_wrong += naive_orient2d(ax, ay, 12, 12, 24, 24) != expected;
      ++cases;
    }
  }
  EXPECT_GT(naive_wrong, cases / 10) << naive_wrong << " of " << cases;
}

// ---------------------------------------------------------------------------------------------
// Triangle intersection (exact)
// ---------------------------------------------------------------------------------------------

// Both argument orders and all vertex rotations / reflections must agree: the structure of the
// test is asymmetric, so this catches a branch that is only right one way round.
void expect_intersect(const Triangle& s, const Triangle& t, bool expected, const char* what) {
  const std::array<Triangle, 6> ss = {Triangle{s.a, s.b, s.c}, Triangle{s.b, s.c, s.a},
                                      Triangle{s.c, s.a, s.b}, Triangle{s.b, s.a, s.c},
                                      Triangle{s.a, s.c, s.b}, Triangle{s.c, s.b, s.a}};
  const std::array<Triangle, 3> ts = {Triangle{t.a, t.b, t.c}, Triangle{t.c, t.a, t.b},
                                      Triangle{t.a, t.c, t.b}};
  for (const Triangle& x : ss) {
    for (const Triangle& y : ts) {
      EXPECT_EQ(s3d::ref::triangles_intersect(x, y), expected) << what;
      EXPECT_EQ(s3d::ref::triangles_intersect(y, x), expected) << what;
    }
  }
}

TEST(TriangleIntersection, TouchingConfigurations) {
  const Triangle base{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const double e = 1e-12;

  // Vertex on face: (0.25, 0.25, 0) lies inside base; the other vertices are above.
  expect_intersect(base, {{0.25, 0.25, 0}, {1, 1, 1}, {-1, 1, 2}}, true, "vertex on face");
  expect_intersect(base, {{0.25, 0.25, e}, {1, 1, 1}, {-1, 1, 2}}, false, "vertex 1e-12 above");
  expect_intersect(base, {{0.25, 0.25, -e}, {1, 1, 1}, {-1, 1, 2}}, true, "vertex 1e-12 through");
  // Vertex on an edge and on a vertex of base.
  expect_intersect(base, {{0.5, 0, 0}, {1, -1, 1}, {0, -1, 2}}, true, "vertex on edge");
  expect_intersect(base, {{1, 0, 0}, {2, 0, 1}, {2, 1, 1}}, true, "vertex on vertex");
  expect_intersect(base, {{1 + e, 0, 0}, {2, 0, 1}, {2, 1, 1}}, false, "vertex 1e-12 off vertex");

  // Edge on edge: t's edge from (0.5, -1, 1) to (0.5, 1, -1) crosses base's edge y = z = 0 at
  // (0.5, 0, 0); the rest of t has y < 0 or z < 0 near there (it meets z = 0 only on the segment
  // from (0.5, 0, 0) to (1.75, -1, 0)), so that crossing is the only common point.
  const Triangle crossing_edge{{0.5, -1, 1}, {0.5, 1, -1}, {3, -1, -1}};
  expect_intersect(base, crossing_edge, true, "edge on edge");
  const Triangle moved{{0.5, -1 - e, 1}, {0.5, 1 - e, -1}, {3, -1 - e, -1}};
  expect_intersect(base, moved, false, "edge 1e-12 off edge");
  // Edge lying on the face (coplanar segment, non-coplanar triangle).
  expect_intersect(base, {{0.1, 0.1, 0}, {0.3, 0.2, 0}, {0.2, 0.2, 1}}, true, "edge on face");

  // Shared edge and identical triangles (adjacent faces of one mesh).
  expect_intersect(base, {{1, 0, 0}, {0, 1, 0}, {1, 1, 0.5}}, true, "shared edge");
  expect_intersect(base, base, true, "identical");
}

TEST(TriangleIntersection, Coplanar) {
  const Triangle base{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const double e = 1e-12;
  expect_intersect(base, {{0.5, 0.5, 0}, {-0.5, 0.2, 0}, {0.2, -0.5, 0}}, true, "overlapping");
  expect_intersect(base, {{0.1, 0.1, 0}, {0.2, 0.1, 0}, {0.1, 0.2, 0}}, true, "contained");
  expect_intersect(base, {{-0.5, -0.5, 0}, {2, -0.5, 0}, {-0.5, 2, 0}}, true, "containing");
  expect_intersect(base, {{2, 2, 0}, {3, 2, 0}, {2, 3, 0}}, false, "disjoint");
  // Touching along the hypotenuse x + y = 1 (vertex (0.5, 0.5) on it), and 1e-12 beyond it.
  expect_intersect(base, {{0.5, 0.5, 0}, {1, 1, 0}, {0.6, 1, 0}}, true, "vertex on edge");
  expect_intersect(base, {{0.5 + e, 0.5, 0}, {1, 1, 0}, {0.6, 1, 0}}, false, "1e-12 apart");
  expect_intersect(base, {{1, 0, 0}, {2, 0, 0}, {2, -1, 0}}, true, "vertex on vertex");
  expect_intersect(base, {{0.5, 0, 0}, {2, 0, 0}, {1, -1, 0}}, true, "collinear edges overlap");

  // The same in the tilted plane x + y + z = 1 (dyadic points, exactly coplanar): the 2D
  // decision must go through a projection chosen by the exact predicate.
  const Triangle tilted{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  expect_intersect(tilted, {{0.5, 0.5, 0}, {0.5, 0, 0.5}, {0.25, 0.25, 0.5}}, true,
                   "tilted, edge midpoints");
  expect_intersect(tilted, {{1, 0, 0}, {1.5, -0.5, 0}, {1.5, 0, -0.5}}, true, "tilted, vertex");
  expect_intersect(tilted, {{1.25, 0, -0.25}, {1.5, -0.5, 0}, {1.5, 0, -0.5}}, false,
                   "tilted, disjoint");
}

TEST(TriangleIntersection, CrossingDisjointAndDegenerate) {
  const Triangle base{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  expect_intersect(base, {{0.2, 0.2, -1}, {0.3, 0.2, 1}, {0.2, 0.3, 1}}, true, "piercing");
  expect_intersect(base, {{-1, 0.3, -1}, {2, 0.3, -1}, {0.5, 0.3, 1}}, true, "crossing band");
  expect_intersect(base, {{0, 0, 1}, {1, 0, 1}, {0, 1, 1}}, false, "parallel above");
  expect_intersect(base, {{2, 2, -1}, {3, 2, 1}, {2, 3, 1}}, false, "plane crossed, far away");
  // Collinear "triangles" are segments.
  expect_intersect(base, {{0.2, 0.2, -1}, {0.2, 0.2, 1}, {0.2, 0.2, 0.5}}, true, "needle through");
  expect_intersect(base, {{0.2, 0.2, 0.1}, {0.2, 0.2, 1}, {0.2, 0.2, 0.5}}, false, "needle above");
  expect_intersect(base, {{0.2, 0.2, 0}, {0.2, 0.2, 0}, {0.2, 0.2, 0}}, true, "point on face");
}

// An independent oracle for generic pairs: the classic interval-overlap test in double, with
// everything within 1e-9 of a decision boundary skipped as ambiguous.
int interval_oracle(const Triangle& s, const Triangle& t) {
  using s3d::kern::cross;
  using s3d::kern::dot;
  constexpr double m = 1e-9;
  const Vec3 ns = s3d::kern::normalized(cross(s.b - s.a, s.c - s.a));
  const Vec3 nt = s3d::kern::normalized(cross(t.b - t.a, t.c - t.a));
  const std::array<double, 3> dt = {dot(t.a - s.a, ns), dot(t.b - s.a, ns), dot(t.c - s.a, ns)};
  const std::array<double, 3> ds = {dot(s.a - t.a, nt), dot(s.b - t.a, nt), dot(s.c - t.a, nt)};
  for (const auto& d : {dt, ds}) {
    for (const double x : d) {
      if (std::fabs(x) < m) return -1;
    }
    if ((d[0] > 0) == (d[1] > 0) && (d[1] > 0) == (d[2] > 0)) return 0;
  }
  const Vec3 dir = cross(ns, nt);
  if (s3d::kern::norm(dir) < 1e-6) return -1;
  // The interval where a triangle meets the line, as parameters along dir: the vertex alone on
  // its side of the other plane, and where its two edges cross that plane.
  auto interval = [&](const Triangle& tri, const std::array<double, 3>& d, double& lo, double& hi) {
    int lone = 0;
    for (int i = 0; i < 3; ++i) {
      const int j = (i + 1) % 3, k = (i + 2) % 3;
      if ((d[i] > 0) != (d[j] > 0) && (d[i] > 0) != (d[k] > 0)) lone = i;
    }
    const int j = (lone + 1) % 3, k = (lone + 2) % 3;
    const Vec3 p1 = tri[lone] + (d[lone] / (d[lone] - d[j])) * (tri[j] - tri[lone]);
    const Vec3 p2 = tri[lone] + (d[lone] / (d[lone] - d[k])) * (tri[k] - tri[lone]);
    lo = std::min(dot(p1, dir), dot(p2, dir));
    hi = std::max(dot(p1, dir), dot(p2, dir));
  };
  double slo, shi, tlo, thi;
  interval(s, ds, slo, shi);
  interval(t, dt, tlo, thi);
  const double overlap = std::min(shi, thi) - std::max(slo, tlo);
  if (std::fabs(overlap) < m) return -1;
  return overlap > 0 ? 1 : 0;
}

TEST(TriangleIntersection, AgreesWithIntervalOracleOnRandomPairs) {
  Rng rng(21);
  int decided = 0, hits = 0;
  for (int n = 0; n < 100000; ++n) {
    const Triangle s{rng.in_cube(), rng.in_cube(), rng.in_cube()};
    const Triangle t{rng.in_cube(), rng.in_cube(), rng.in_cube()};
    const int oracle = interval_oracle(s, t);
    if (oracle < 0) continue;
    ++decided;
    hits += oracle;
    ASSERT_EQ(s3d::ref::triangles_intersect(s, t), oracle == 1) << n;
    ASSERT_EQ(s3d::ref::triangles_intersect(t, s), oracle == 1) << n;
  }
  EXPECT_GT(decided, 99000);
  EXPECT_GT(hits, 5000);  // both answers are well represented
  EXPECT_LT(hits, decided - 5000);
}

// ---------------------------------------------------------------------------------------------
// Triangle distance (double)
// ---------------------------------------------------------------------------------------------

TEST(TriangleDistance, KnownValues) {
  const Triangle base{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  auto d = s3d::ref::triangle_distance(base, {{0, 0, 0.5}, {1, 0, 0.5}, {0, 1, 0.5}});
  EXPECT_NEAR(d.distance, 0.5, 1e-15);
  EXPECT_FALSE(d.intersect);
  // Skew edges: base's edge along x at height 0 and t's edge along y at height 1 above (0.5, *).
  d = s3d::ref::triangle_distance(base, {{0.5, -1, 1}, {0.5, 1, 1}, {0.5, 0, 3}});
  EXPECT_NEAR(d.distance, 1.0, 1e-15);
  // Vertex over the hypotenuse's midpoint, 0.3 out in the plane and 0.4 up: distance 0.5.
  const Vec3 out = s3d::kern::normalized(Vec3{1, 1, 0});
  const Vec3 v = Vec3{0.5, 0.5, 0.4} + 0.3 * out;
  d = s3d::ref::triangle_distance(base, {v, v + Vec3{1, 1, 0}, v + Vec3{1, 0, 1}});
  EXPECT_NEAR(d.distance, 0.5, 1e-15);
  EXPECT_NEAR(s3d::kern::norm(d.p - Vec3{0.5, 0.5, 0}), 0.0, 1e-15);
  // Intersecting: distance 0 and a common point on both.
  const Triangle pierce{{0.2, 0.2, -1}, {0.3, 0.2, 1}, {0.2, 0.3, 1}};
  d = s3d::ref::triangle_distance(base, pierce);
  EXPECT_TRUE(d.intersect);
  EXPECT_EQ(d.distance, 0.0);
  EXPECT_TRUE(on_triangle(d.p, base, 1e-12));
  EXPECT_TRUE(on_triangle(d.p, pierce, 1e-12));
}

// Brute force: the minimum distance over a barycentric grid of N subdivisions on each triangle.
// Every point of a triangle is within (longest edge / N) of a grid point, so the true distance d
// satisfies d <= sampled <= d + h_s + h_t.
double sampled_distance(const Triangle& s, const Triangle& t, int n, double& slack) {
  auto grid = [n](const Triangle& tri) {
    std::vector<Vec3> pts;
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; i + j <= n; ++j) {
        const double u = static_cast<double>(i) / n, w = static_cast<double>(j) / n;
        pts.push_back(tri.a + u * (tri.b - tri.a) + w * (tri.c - tri.a));
      }
    }
    return pts;
  };
  auto longest = [](const Triangle& tri) {
    return std::max({s3d::kern::norm(tri.b - tri.a), s3d::kern::norm(tri.c - tri.b),
                     s3d::kern::norm(tri.a - tri.c)});
  };
  slack = (longest(s) + longest(t)) / n;
  const std::vector<Vec3> ps = grid(s), pt = grid(t);
  double best = INFINITY;
  for (const Vec3& p : ps) {
    for (const Vec3& q : pt) best = std::min(best, s3d::kern::norm2(p - q));
  }
  return std::sqrt(best);
}

TEST(TriangleDistance, AgreesWithBruteForceSampling) {
  Rng rng(31);
  int intersecting = 0;
  for (int n = 0; n < 60; ++n) {
    Triangle s{rng.in_cube(), rng.in_cube(), rng.in_cube()};
    Triangle t{rng.in_cube(), rng.in_cube(), rng.in_cube()};
    if (n % 3 == 1) {  // nearly parallel, stacked
      const Vec3 lift{rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(0.01, 0.3)};
      t = {s.a + lift, s.b + lift + 1e-4 * rng.in_cube(), s.c + lift};
    } else if (n % 3 == 2) {  // thin slivers
      t = {t.a, t.b, t.a + 0.5 * (t.b - t.a) + 0.01 * rng.in_cube()};
    }
    const auto d = s3d::ref::triangle_distance(s, t);
    double slack = 0.0;
    const double brute = sampled_distance(s, t, 40, slack);
    EXPECT_LE(d.distance, brute + 1e-12) << n;
    EXPECT_GE(d.distance, brute - slack - 1e-12) << n;
    EXPECT_NEAR(s3d::kern::norm(d.p - d.q), d.distance, 1e-12) << n;
    EXPECT_TRUE(on_triangle(d.p, s, 1e-9)) << n;
    EXPECT_TRUE(on_triangle(d.q, t, 1e-9)) << n;
    intersecting += d.intersect;
  }
  EXPECT_GT(intersecting, 0);
}

// Touching by construction, then lifted: t has a vertex p inside s and lies on the positive side
// of s's plane; moved by h along s's unit normal, every point of t is at height >= h and p + h n
// is at distance h from p, so the distance is exactly h (and h <= 0 means they intersect).
TEST(TriangleDistance, LiftedTouchingPairsAtAllScales) {
  Rng rng(32);
  for (int n = 0; n < 2000; ++n) {
    const Triangle s{rng.in_cube(), rng.in_cube(), rng.in_cube()};
    const Vec3 normal = s3d::kern::normalized(s3d::kern::cross(s.b - s.a, s.c - s.a));
    const double u = rng.uniform(0.05, 0.9), w = rng.uniform(0.05, 0.95 - u);
    const Vec3 p = s.a + u * (s.b - s.a) + w * (s.c - s.a);
    auto above = [&]() {
      const Vec3 r = rng.unit_vector();
      return r + (std::fabs(s3d::kern::dot(r, normal)) + 0.2 - s3d::kern::dot(r, normal)) * normal;
    };
    const Vec3 e1 = above(), e2 = above();
    for (const double h : {0.3, 1e-6, 1e-12, 0.0, -1e-12}) {
      const Vec3 lift = h * normal;
      const Triangle t{p + lift, p + e1 + lift, p + e2 + lift};
      const auto d = s3d::ref::triangle_distance(s, t);
      if (h > 0.0) {
        EXPECT_FALSE(d.intersect) << n << ' ' << h;
        EXPECT_NEAR(d.distance, h, 1e-14) << n << ' ' << h;  // rounding of unit-size inputs
      } else if (h < 0.0) {
        EXPECT_TRUE(d.intersect) << n << ' ' << h;
        EXPECT_EQ(d.distance, 0.0);
      } else {
        EXPECT_NEAR(d.distance, 0.0, 1e-14) << n;  // p is on s's plane up to rounding
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Pack checker
// ---------------------------------------------------------------------------------------------

class PackChecker : public ::testing::Test {
 protected:
  const Mesh ico = icosahedron();
  const Mat3 id{};
  // Vertex 0 of the icosahedron and its face 0 (normal and centroid).
  Vec3 vertex() const { return ico.v[0]; }
  Vec3 face_normal(std::size_t f) const {
    const auto& t = ico.t[f];
    return s3d::kern::normalized(
        s3d::kern::cross(ico.v[t[1]] - ico.v[t[0]], ico.v[t[2]] - ico.v[t[0]]));
  }
  Vec3 face_centroid(std::size_t f) const {
    const auto& t = ico.t[f];
    return (1.0 / 3.0) * (ico.v[t[0]] + ico.v[t[1]] + ico.v[t[2]]);
  }
  // A big box well away from the grains, so walls and floor play no part unless wanted.
  static constexpr std::array<double, 3> kFarOrigin{-50, -50, -50};
  static constexpr std::array<double, 3> kFarSize{100, 100, 100};
};

TEST_F(PackChecker, IcosahedronHelperIsAValidGrain) {
  ASSERT_EQ(ico.v.size(), 12u);
  ASSERT_EQ(ico.t.size(), 20u);
  double volume = 0.0;
  const Vec3 c = s3d::ref::solid_centroid(ico.v, ico.t, volume);
  // Volume of the regular icosahedron with circumradius 1: (5/12)(3 + sqrt 5) a^3, a = 4 s^2.
  const double a = 1.0 / std::sin(2.0 * std::numbers::pi / 5.0);
  EXPECT_NEAR(volume, 5.0 / 12.0 * (3.0 + std::sqrt(5.0)) * a * a * a, 1e-12);
  EXPECT_NEAR(s3d::kern::norm(c), 0.0, 1e-15);
  EXPECT_NEAR(s3d::ref::winding_number({0.1, 0.2, 0.1}, ico.v, ico.t, {}), 1.0, 1e-12);
  EXPECT_NEAR(s3d::ref::winding_number({2, 0, 0}, ico.v, ico.t, {}), 0.0, 1e-12);
}

TEST_F(PackChecker, VertexOnVertexTouchingPasses) {
  // B is A moved by 2v: B's vertex -v lands exactly on A's vertex v (2v - v is exact), and the
  // two lie on either side of the plane x . v = 1, which each meets only at v.
  const Vec3 v = vertex();
  const s3d::Pack p =
      make_pack(ico, {placed(ico, id, {}), placed(ico, id, 2.0 * v)}, kFarOrigin, kFarSize);
  const auto ip = s3d::ref::check_interpenetration(p, 1e-9);
  EXPECT_TRUE(ip.ok()) << ip.message();

  const auto rest = s3d::ref::check_resting(p, 1e-9);
  EXPECT_TRUE(rest.ok()) << rest.message();
  ASSERT_EQ(rest.grains[0].touching_grains, std::vector<std::uint32_t>{1});
  ASSERT_EQ(rest.grains[1].touching_grains, std::vector<std::uint32_t>{0});
  EXPECT_EQ(rest.grains[0].nearest_grain_gap, 0.0);
  // One contact, at the shared vertex.
  ASSERT_EQ(rest.grains[0].contacts.size(), 1u);
  EXPECT_LT(s3d::kern::norm(rest.grains[0].contacts[0].point - v), 1e-12);
  EXPECT_FALSE(rest.grains[0].on_floor);
  EXPECT_FALSE(s3d::ref::cg_inside_support(rest.grains[1].contact_positions(),
                                           rest.grains[1].centroid, 1e-9));
}

TEST_F(PackChecker, VertexOnFaceTouchingPasses) {
  // B turned so its vertex 0 points along -n and placed with that vertex on the centre of A's
  // face 0 (normal n): B lies in n . x >= inradius, A in n . x <= inradius.
  const Vec3 n = face_normal(0);
  const Mat3 rot = rotation_between(vertex(), -n);
  const Vec3 at = face_centroid(0) + n;
  const s3d::Pack p =
      make_pack(ico, {placed(ico, id, {}), placed(ico, rot, at)}, kFarOrigin, kFarSize);
  const auto ip = s3d::ref::check_interpenetration(p, 1e-9);
  EXPECT_TRUE(ip.ok()) << ip.message();
  const auto rest = s3d::ref::check_resting(p, 1e-9);
  EXPECT_TRUE(rest.ok()) << rest.message();
  ASSERT_FALSE(rest.grains[1].contacts.empty());
  for (const auto& c : rest.grains[1].contacts) {
    EXPECT_LT(s3d::kern::norm(c.point - face_centroid(0)), 1e-9);
  }
}

TEST_F(PackChecker, OverlapBeyondToleranceFails) {
  // Vertex tips overlapping by 1e-3 along v (D = 2 for both grains).
  const Vec3 v = vertex();
  const s3d::Pack p = make_pack(ico, {placed(ico, id, {}), placed(ico, id, (2.0 - 1e-3) * v)},
                                kFarOrigin, kFarSize);
  // Each tip moves in by rel_depth x D = 2e-4: 4e-4 in all, less than the 1e-3 overlap.
  const auto strict = s3d::ref::check_interpenetration(p, 1e-4);
  EXPECT_FALSE(strict.ok());
  EXPECT_EQ(strict.offending_pairs, 1u);
  ASSERT_EQ(strict.first.size(), 1u);
  EXPECT_EQ(strict.first[0].a, 0u);
  EXPECT_EQ(strict.first[0].b, 1u);
  EXPECT_NE(strict.message().find("0-1"), std::string::npos) << strict.message();
  // Each tip moves in by 2e-3: 4e-3 in all, more than the overlap; tolerated.
  EXPECT_TRUE(s3d::ref::check_interpenetration(p, 1e-3).ok());
}

TEST_F(PackChecker, SeparatedGrainsPassInterpenetrationButDoNotRest) {
  const Vec3 v = vertex();
  const s3d::Pack p =
      make_pack(ico, {placed(ico, id, {}), placed(ico, id, 2.1 * v)}, kFarOrigin, kFarSize);
  EXPECT_TRUE(s3d::ref::check_interpenetration(p, 1e-6).ok());
  const auto rest = s3d::ref::check_resting(p, 1e-6);
  EXPECT_FALSE(rest.ok());
  EXPECT_EQ(rest.untouched, 2u);
  for (const auto& g : rest.grains) {
    EXPECT_TRUE(g.touching_grains.empty());
    EXPECT_TRUE(g.contacts.empty());
    EXPECT_NEAR(g.nearest_grain_gap, 0.1, 1e-12);  // tip to tip along v
  }
  EXPECT_EQ(rest.grains[0].nearest_grain, 1u);
  EXPECT_NE(rest.message().find("nearest grain 1 at 0.1"), std::string::npos) << rest.message();

  // The same two grains side by side on the floor, 0.1 apart: both rest (on the floor).
  const Vec3 side = s3d::kern::normalized(Vec3{v.x, 0.0, v.z});
  const double reach = s3d::kern::dot(v, side);  // v is the extreme vertex along `side`
  std::vector<Vec3> a = placed(ico, id, {}), b = placed(ico, id, (2.0 * reach + 0.1) * side);
  const double floor = std::min(min_y(a), min_y(b));
  ASSERT_EQ(min_y(a), min_y(b));
  const s3d::Pack q = make_pack(ico, {a, b}, {-50, floor, -50}, {100, 100, 100});
  const auto rest_floor = s3d::ref::check_resting(q, 1e-6);
  EXPECT_TRUE(rest_floor.ok()) << rest_floor.message();
  for (const auto& g : rest_floor.grains) {
    EXPECT_TRUE(g.on_floor);
    EXPECT_TRUE(g.touching_grains.empty());
    EXPECT_EQ(g.floor_gap, 0.0);
  }
}

TEST_F(PackChecker, FaceOnFaceStackRestsOnSupportPolygons) {
  // A with face 0 turned down; the icosahedron is centrally symmetric, so the opposite face is
  // horizontal on top. B is A lifted by A's height: B's bottom face lies on A's top face, and
  // the two (point reflections of each other) overlap in a hexagram.
  const Mat3 rot = rotation_between(face_normal(0), {0, -1, 0});
  std::vector<Vec3> a = placed(ico, rot, {});
  const double bottom = min_y(a);
  double top = -INFINITY;
  for (const Vec3& x : a) top = std::max(top, x.y);
  std::vector<Vec3> b = placed(ico, rot, {0, top - bottom, 0});
  const s3d::Pack p = make_pack(ico, {a, b}, {-5, bottom, -5}, {10, 10, 10});

  const auto ip = s3d::ref::check_interpenetration(p, 1e-9);
  EXPECT_TRUE(ip.ok()) << ip.message();
  const auto rest = s3d::ref::check_resting(p, 1e-9);
  ASSERT_TRUE(rest.ok()) << rest.message();

  const auto& ga = rest.grains[0];
  const auto& gb = rest.grains[1];
  EXPECT_TRUE(ga.on_floor);
  EXPECT_EQ(ga.touching_grains, std::vector<std::uint32_t>{1});
  EXPECT_EQ(gb.touching_grains, std::vector<std::uint32_t>{0});
  EXPECT_FALSE(gb.on_floor);
  std::size_t floor_contacts = 0;
  for (const auto& c : ga.contacts) floor_contacts += c.kind == s3d::ref::ContactKind::floor;
  EXPECT_EQ(floor_contacts, 3u);  // the three vertices of the bottom face
  // The hexagram has 6 outer corners (edge crossings): at least those are B's contacts.
  EXPECT_GE(gb.contacts.size(), 6u);
  EXPECT_TRUE(s3d::ref::cg_inside_support(ga.contact_positions(), ga.centroid, 1e-9));
  EXPECT_TRUE(s3d::ref::cg_inside_support(gb.contact_positions(), gb.centroid, 1e-9));

  // A balanced on a vertex has a single floor contact: no support polygon.
  const std::vector<Vec3> tip = placed(ico, rotation_between(vertex(), {0, -1, 0}), {});
  const s3d::Pack q = make_pack(ico, {tip}, {-5, min_y(tip), -5}, {10, 10, 10});
  const auto rest_tip = s3d::ref::check_resting(q, 1e-9);
  ASSERT_TRUE(rest_tip.ok());
  EXPECT_EQ(rest_tip.grains[0].contacts.size(), 1u);
  EXPECT_FALSE(s3d::ref::cg_inside_support(rest_tip.grains[0].contact_positions(),
                                           rest_tip.grains[0].centroid, 1e-9));
}

TEST_F(PackChecker, FlatPlatesFaceOnFace) {
  // Mica-like plates, 1:20: the face-down icosahedron squashed vertically, so its bottom and top
  // faces stay horizontal. B lies flat on A; then B sunk into A by a tenth of the thickness.
  const Mat3 rot = rotation_between(face_normal(0), {0, -1, 0});
  std::vector<Vec3> a = placed(ico, rot, {});
  for (Vec3& x : a) x.y *= 0.05;
  const double bottom = min_y(a);
  double top = -INFINITY;
  for (const Vec3& x : a) top = std::max(top, x.y);
  const double thickness = top - bottom;
  auto lifted = [&](double h) {
    std::vector<Vec3> b = a;
    for (Vec3& x : b) x.y += h;
    return b;
  };
  const s3d::Pack stacked = make_pack(ico, {a, lifted(thickness)}, {-5, bottom, -5}, {10, 10, 10});
  EXPECT_TRUE(s3d::ref::check_interpenetration(stacked, 1e-6).ok());
  const auto rest = s3d::ref::check_resting(stacked, 1e-9);
  ASSERT_TRUE(rest.ok()) << rest.message();
  EXPECT_EQ(rest.grains[1].touching_grains, std::vector<std::uint32_t>{0});
  EXPECT_TRUE(s3d::ref::cg_inside_support(rest.grains[1].contact_positions(),
                                          rest.grains[1].centroid, 1e-9));
  // Sunk by 0.1 x thickness (about 4e-3 of the diameter): the faces lie near the centroid, so
  // shrinking by rel_depth = 1e-3 moves them only ~1e-3 x thickness and the overlap remains.
  const s3d::Pack sunk =
      make_pack(ico, {a, lifted(0.9 * thickness)}, {-5, bottom, -5}, {10, 10, 10});
  EXPECT_FALSE(s3d::ref::check_interpenetration(sunk, 1e-3).ok());
}

TEST_F(PackChecker, GrainInsideAnotherFails) {
  // No surfaces cross, but the small grain lies wholly inside the big one.
  const s3d::Pack p = make_pack(ico, {placed(ico, id, {}), placed(ico, id, {0.1, 0, 0}, 0.3)},
                                kFarOrigin, kFarSize);
  const auto ip = s3d::ref::check_interpenetration(p, 1e-6);
  EXPECT_FALSE(ip.ok());
  EXPECT_EQ(ip.offending_pairs, 1u);
  // And the other way round in id order.
  const s3d::Pack q = make_pack(ico, {placed(ico, id, {0.1, 0, 0}, 0.3), placed(ico, id, {})},
                                kFarOrigin, kFarSize);
  EXPECT_EQ(s3d::ref::check_interpenetration(q, 1e-6).offending_pairs, 1u);
}

TEST_F(PackChecker, InsideOutMeshIsFlagged) {
  Mesh inverted = ico;
  for (auto& t : inverted.t) std::swap(t[1], t[2]);
  const s3d::Pack p = make_pack(inverted, {placed(inverted, id, {})}, kFarOrigin, kFarSize);
  const auto ip = s3d::ref::check_interpenetration(p, 1e-6);
  EXPECT_FALSE(ip.ok());
  EXPECT_EQ(ip.bad_meshes, std::vector<std::uint32_t>{0});
}

TEST_F(PackChecker, SideWallContacts) {
  // Grain pressed against the x-low wall (its extreme vertex exactly on it) in a walled box.
  std::vector<Vec3> g = placed(ico, id, {});
  double lo_x = INFINITY;
  for (const Vec3& x : g) lo_x = std::min(lo_x, x.x);
  const s3d::Pack p = make_pack(ico, {g}, {lo_x, -50, -5}, {10, 100, 10}, s3d::SidesMode::wall);
  const auto rest = s3d::ref::check_resting(p, 1e-9);
  EXPECT_TRUE(rest.ok());
  EXPECT_TRUE(rest.grains[0].on_wall[s3d::ref::kWallXLow]);
  EXPECT_FALSE(rest.grains[0].on_wall[s3d::ref::kWallXHigh]);
  EXPECT_FALSE(rest.grains[0].on_floor);
  EXPECT_EQ(rest.grains[0].wall_gap[s3d::ref::kWallXLow], 0.0);
  // With periodic sides there are no walls: the same grain touches nothing.
  s3d::Pack q = p;
  q.scene.sides = s3d::SidesMode::periodic;
  EXPECT_FALSE(s3d::ref::check_resting(q, 1e-9).ok());
}

TEST_F(PackChecker, PeriodicImageOverlapFails) {
  // Box [0, 10]^3. A straddles x = 10 (centre 9.9; its +x extreme is an edge at x = 9.9 + mx).
  // B sits near x = 0 with its -x extreme edge at 1.5 - mx, i.e. 0.1 inside A's image (shifted by
  // -10), the two edges parallel to z: the image overlaps B by about 0.1.
  double mx = 0.0;
  for (const Vec3& x : ico.v) mx = std::max(mx, x.x);
  const std::array<double, 3> origin{0, 0, 0}, size{10, 10, 10};
  const std::vector<Vec3> a = placed(ico, id, {9.9, 5, 5}),
                          b = placed(ico, id, {2 * mx - 0.2, 5, 5});
  const s3d::Pack periodic = make_pack(ico, {a, b}, origin, size, s3d::SidesMode::periodic);
  const auto ip = s3d::ref::check_interpenetration(periodic, 1e-4);
  EXPECT_FALSE(ip.ok());
  ASSERT_EQ(ip.first.size(), 1u);
  EXPECT_EQ(ip.first[0].a, 0u);
  EXPECT_EQ(ip.first[0].b, 1u);
  EXPECT_EQ(ip.first[0].shift_x, 1);  // B at +10 meets A
  EXPECT_EQ(ip.first[0].shift_z, 0);
  EXPECT_NE(ip.message().find("[image 1,0]"), std::string::npos) << ip.message();
  // Without periodic sides the two are far apart.
  const s3d::Pack walled = make_pack(ico, {a, b}, origin, size, s3d::SidesMode::wall);
  EXPECT_TRUE(s3d::ref::check_interpenetration(walled, 1e-4).ok());

  // A grain wider than the period overlaps its own image: reported once, at the + shift.
  const s3d::Pack narrow = make_pack(ico, {placed(ico, id, {0.75, 5, 5})}, origin, {1.5, 10, 10},
                                     s3d::SidesMode::periodic);
  const auto self = s3d::ref::check_interpenetration(narrow, 1e-4);
  EXPECT_EQ(self.offending_pairs, 1u);
  ASSERT_EQ(self.first.size(), 1u);
  EXPECT_EQ(self.first[0].a, 0u);
  EXPECT_EQ(self.first[0].b, 0u);
  EXPECT_EQ(self.first[0].shift_x, 1);

  // Diagonal image (both x and z shifted): A near the (10, 10) corner, B near (0, 0).
  const std::vector<Vec3> c = placed(ico, id, {9.9, 5, 9.9}), d = placed(ico, id, {0.3, 5, 0.3});
  const auto diag = s3d::ref::check_interpenetration(
      make_pack(ico, {c, d}, origin, size, s3d::SidesMode::periodic), 1e-4);
  ASSERT_EQ(diag.first.size(), 1u);
  EXPECT_EQ(diag.first[0].shift_x, 1);
  EXPECT_EQ(diag.first[0].shift_z, 1);
}

TEST_F(PackChecker, PeriodicImageTouchingRests) {
  // As above but B's -x edge exactly meets the image's +x edge (up to rounding): no overlap,
  // and each grain rests on the other through the period, with contacts in its own frame.
  double mx = 0.0;
  for (const Vec3& x : ico.v) mx = std::max(mx, x.x);
  const std::vector<Vec3> a = placed(ico, id, {9.9, 5, 5}),
                          b = placed(ico, id, {2 * mx - 0.1, 5, 5});
  const s3d::Pack p = make_pack(ico, {a, b}, {0, 0, 0}, {10, 10, 10}, s3d::SidesMode::periodic);
  const auto ip = s3d::ref::check_interpenetration(p, 1e-9);
  EXPECT_TRUE(ip.ok()) << ip.message();
  const auto rest = s3d::ref::check_resting(p, 1e-9);
  ASSERT_TRUE(rest.ok()) << rest.message();
  EXPECT_EQ(rest.grains[0].touching_grains, std::vector<std::uint32_t>{1});
  EXPECT_EQ(rest.grains[1].touching_grains, std::vector<std::uint32_t>{0});
  ASSERT_FALSE(rest.grains[0].contacts.empty());
  ASSERT_FALSE(rest.grains[1].contacts.empty());
  for (const auto& c : rest.grains[0].contacts) EXPECT_NEAR(c.point.x, 9.9 + mx, 1e-9);
  for (const auto& c : rest.grains[1].contacts) EXPECT_NEAR(c.point.x, mx - 0.1, 1e-9);
}

TEST(SupportPolygon, HullInclusionWithTolerance) {
  using s3d::ref::cg_inside_support;
  const std::vector<Vec3> square = {{0, 7, 0}, {1, 3, 0}, {1, 0, 1}, {0, 0, 1}, {0.5, 0, 0.5}};
  EXPECT_TRUE(cg_inside_support(square, {0.5, 9, 0.5}, 0.0));
  EXPECT_TRUE(cg_inside_support(square, {1.0, 9, 0.5}, 0.0));  // on an edge: inclusive
  EXPECT_TRUE(cg_inside_support(square, {1.0, 9, 1.0}, 0.0));  // on a corner
  EXPECT_TRUE(cg_inside_support(square, {1.0 + 5e-10, 0, 0.5}, 1e-9));
  EXPECT_FALSE(cg_inside_support(square, {1.0 + 2e-9, 0, 0.5}, 1e-9));
  EXPECT_FALSE(cg_inside_support(square, {-0.5, 0, 0.5}, 1e-9));
  // Fewer than three non-collinear points: never supported, however close the CG.
  EXPECT_FALSE(cg_inside_support({{0, 0, 0}, {1, 0, 1}}, {0.5, 0, 0.5}, 1e-9));
  EXPECT_FALSE(
      cg_inside_support({{0, 0, 0}, {1, 0, 1}, {2, 5, 2}, {0.5, 0, 0.5}}, {0.5, 0, 0.5}, 1e-9));
  EXPECT_FALSE(cg_inside_support({{0, 0, 0}, {0, 1, 0}, {0, 2, 0}}, {0, 0, 0}, 1e-9));
  // Collinear within 1 ulp is still a (thin) triangle, decided exactly.
  EXPECT_TRUE(
      cg_inside_support({{0, 0, 0}, {2, 0, 2}, {1, 0, std::nextafter(1.0, 2.0)}}, {1, 0, 1}, 0.0));
}

// ---------------------------------------------------------------------------------------------
// Cost on a synthetic pack
// ---------------------------------------------------------------------------------------------

// Synthetic packs of about 2,000 once-refined icosahedra (80 triangles, circumradius 1, so D = 2).
//  - chains: a 13 x 12 x 13 lattice of spacing 2; each grain turned so that a vertex points along
//    +x (the mesh is centrally symmetric, so another points along -x), then spun randomly about
//    x. Neighbours along x touch vertex to vertex, so every grain rests; the others are apart.
//  - fcc: 8 x 8 x 8 face-centred cubic cells (2,048 grains), nearest neighbours 2 apart along
//    the 12 face diagonals, random orientations. No two grains can overlap (each lies within its
//    circumscribed unit sphere) but they come within a few percent of touching at oblique
//    angles, so grain bounds overlap heavily: the costly case for both checks.
//  - squeezed: the fcc pack with neighbours 1.9 apart, so that most neighbours overlap.
Mat3 random_rotation(Rng& rng) {
  // Uniform random unit quaternion (Shoemake), as a matrix.
  const double u1 = rng.uniform01(), u2 = rng.uniform(0, 2 * std::numbers::pi),
               u3 = rng.uniform(0, 2 * std::numbers::pi);
  const double w = std::sqrt(1 - u1) * std::sin(u2), x = std::sqrt(1 - u1) * std::cos(u2),
               y = std::sqrt(u1) * std::sin(u3), z = std::sqrt(u1) * std::cos(u3);
  Mat3 m;
  m.r[0] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)};
  m.r[1] = {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)};
  m.r[2] = {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)};
  return m;
}

s3d::Pack chain_pack(s3d::SidesMode sides, std::uint64_t seed) {
  const Mesh m = refine(icosahedron());
  Rng rng(seed);
  const int nx = 13, ny = 12, nz = 13;
  std::vector<std::vector<Vec3>> grains;
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      for (int k = 0; k < nz; ++k) {
        const Mat3 rot = axis_angle({1, 0, 0}, rng.uniform(0, 2 * std::numbers::pi)) *
                         rotation_between(m.v[0], {1, 0, 0});
        grains.push_back(placed(m, rot, {2.0 * i + 1, 2.0 * j + 1, 2.0 * k + 1}));
      }
    }
  }
  return make_pack(m, grains, {0, 0, 0}, {2.0 * nx, 2.0 * ny + 10, 2.0 * nz}, sides);
}

s3d::Pack fcc_pack(double neighbour_distance, s3d::SidesMode sides, std::uint64_t seed) {
  const Mesh m = refine(icosahedron());
  Rng rng(seed);
  const int cells = 8;
  const double a = neighbour_distance * std::sqrt(2.0);  // cubic cell edge
  const std::array<Vec3, 4> basis = {Vec3{0, 0, 0}, Vec3{0.5, 0.5, 0}, Vec3{0.5, 0, 0.5},
                                     Vec3{0, 0.5, 0.5}};
  std::vector<std::vector<Vec3>> grains;
  for (int i = 0; i < cells; ++i) {
    for (int j = 0; j < cells; ++j) {
      for (int k = 0; k < cells; ++k) {
        for (const Vec3& b : basis) {
          const Vec3 at = a * (Vec3{double(i), double(j), double(k)} + b) + Vec3{1, 1, 1};
          grains.push_back(placed(m, random_rotation(rng), at));
        }
      }
    }
  }
  // Periodic: the lattice period. Walled: one circumradius of room beyond the outermost centres.
  const double side = sides == s3d::SidesMode::periodic ? a * cells : a * (cells - 0.5) + 2;
  return make_pack(m, grains, {0, 0, 0}, {side, a * cells + 10, side}, sides);
}

template <class F>
double seconds(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

TEST(PackCheckerCost, SyntheticPacksOf2000Grains) {
  using s3d::SidesMode;
  struct Case {
    const char* name;
    s3d::Pack pack;
    bool valid;     // no interpenetration by construction
    bool all_rest;  // every grain touches something by construction
  };
  std::vector<Case> cases;
  cases.push_back({"chains, walled", chain_pack(SidesMode::wall, 41), true, true});
  cases.push_back({"chains, periodic", chain_pack(SidesMode::periodic, 41), true, true});
  cases.push_back({"fcc, walled", fcc_pack(2.0, SidesMode::wall, 43), true, false});
  cases.push_back({"fcc, periodic", fcc_pack(2.0, SidesMode::periodic, 43), true, false});
  cases.push_back({"fcc squeezed 1.9", fcc_pack(1.9, SidesMode::wall, 44), false, false});
  ASSERT_EQ(cases[0].pack.grains.size(), 2028u);
  ASSERT_EQ(cases[2].pack.grains.size(), 2048u);
  ASSERT_EQ(cases[0].pack.triangles_of(0).size(), 80u);

  std::printf("[ cost     ] %-18s %8s %10s %12s %9s | %8s %10s\n", "pack", "interp s", "grain prs",
              "tri tests", "offending", "rest s", "untouched");
  for (const Case& c : cases) {
    s3d::ref::PackCheck ip;
    s3d::ref::ContactCheck rest;
    const double t_ip = seconds([&] { ip = s3d::ref::check_interpenetration(c.pack, 1e-6); });
    const double t_rest = seconds([&] { rest = s3d::ref::check_resting(c.pack, 1e-6); });
    std::printf("[ cost     ] %-18s %8.3f %10zu %12zu %9zu | %8.3f %10zu\n", c.name, t_ip,
                ip.grain_pairs_tested, ip.triangle_pairs_tested, ip.offending_pairs, t_rest,
                rest.untouched);
    EXPECT_EQ(ip.ok(), c.valid) << c.name << ": " << ip.message();
    if (c.all_rest) {
      EXPECT_TRUE(rest.ok()) << c.name << ": " << rest.message();
    }
    if (!c.valid) {
      EXPECT_GT(ip.offending_pairs, 2000u) << c.name;
    }
  }
  // Periodic chains: every grain touches both x-neighbours, through the period at the ends.
  const auto rest = s3d::ref::check_resting(cases[1].pack, 1e-6);
  for (const auto& g : rest.grains) EXPECT_GE(g.touching_grains.size(), 2u);
}

}  // namespace

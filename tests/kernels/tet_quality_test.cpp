// kern::tet_quality against references built from the definitions in long double: the
// circumcentre by Gaussian elimination on the equal-distance equations, the inradius as 3V over
// the surface, each dihedral angle as the angle between the two faces' directions seen along the
// edge (the other two vertices projected on the plane normal to it).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>

#include "kernels/tet_quality.h"

namespace {

using s3d::kern::TetQuality;
using s3d::kern::Vec3;
using L3 = std::array<long double, 3>;

L3 to_l(Vec3 v) { return {v.x, v.y, v.z}; }
L3 sub(L3 a, L3 b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
long double dotl(L3 a, L3 b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
L3 crossl(L3 a, L3 b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }
long double norml(L3 a) { return std::sqrt(dotl(a, a)); }

struct Reference {
  long double radius_ratio, min_dihedral_deg, max_dihedral_deg;
};

Reference reference(const std::array<Vec3, 4>& tet) {
  std::array<L3, 4> p;
  for (int i = 0; i < 4; ++i) p[i] = to_l(tet[i]);
  // |x - p_i|^2 = |x - p_0|^2 for i = 1..3: 2 (p_i - p_0) . x = |p_i|^2 - |p_0|^2.
  long double m[3][4];
  for (int i = 0; i < 3; ++i) {
    const L3 d = sub(p[i + 1], p[0]);
    for (int k = 0; k < 3; ++k) m[i][k] = 2 * d[k];
    m[i][3] = dotl(p[i + 1], p[i + 1]) - dotl(p[0], p[0]);
  }
  for (int c = 0; c < 3; ++c) {  // partial pivoting
    int best = c;
    for (int r = c + 1; r < 3; ++r)
      if (std::abs(m[r][c]) > std::abs(m[best][c])) best = r;
    for (int k = 0; k < 4; ++k) std::swap(m[c][k], m[best][k]);
    for (int r = 0; r < 3; ++r)
      if (r != c) {
        const long double f = m[r][c] / m[c][c];
        for (int k = c; k < 4; ++k) m[r][k] -= f * m[c][k];
      }
  }
  const L3 centre = {m[0][3] / m[0][0], m[1][3] / m[1][1], m[2][3] / m[2][2]};
  const long double circumradius = norml(sub(centre, p[0]));
  const long double volume = std::abs(dotl(sub(p[1], p[0]), crossl(sub(p[2], p[0]), sub(p[3], p[0])))) / 6;
  long double area = 0;
  const int faces[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
  for (const auto& f : faces) area += norml(crossl(sub(p[f[1]], p[f[0]]), sub(p[f[2]], p[f[0]]))) / 2;
  Reference r{circumradius / (3 * (3 * volume / area)), 180, 0};
  const int edges[6][4] = {{0, 1, 2, 3}, {0, 2, 1, 3}, {0, 3, 1, 2}, {1, 2, 0, 3}, {1, 3, 0, 2}, {2, 3, 0, 1}};
  for (const auto& e : edges) {
    const L3 axis = sub(p[e[1]], p[e[0]]);
    const auto across = [&](int v) {  // the component of p_v - p_e0 normal to the edge
      const L3 d = sub(p[v], p[e[0]]);
      const long double t = dotl(d, axis) / dotl(axis, axis);
      return L3{d[0] - t * axis[0], d[1] - t * axis[1], d[2] - t * axis[2]};
    };
    const L3 a = across(e[2]), b = across(e[3]);
    const long double angle = std::atan2(norml(crossl(a, b)), dotl(a, b)) * 180 / 3.14159265358979323846264338327950288L;
    r.min_dihedral_deg = std::min(r.min_dihedral_deg, angle);
    r.max_dihedral_deg = std::max(r.max_dihedral_deg, angle);
  }
  return r;
}

void expect_matches(const std::array<Vec3, 4>& t, double rel = 1e-9) {
  const TetQuality q = s3d::kern::tet_quality(t[0], t[1], t[2], t[3]);
  const Reference r = reference(t);
  EXPECT_NEAR(q.radius_ratio, static_cast<double>(r.radius_ratio), rel * static_cast<double>(r.radius_ratio));
  EXPECT_NEAR(q.min_dihedral_deg, static_cast<double>(r.min_dihedral_deg), 1e-7);
  EXPECT_NEAR(q.max_dihedral_deg, static_cast<double>(r.max_dihedral_deg), 1e-7);
}

TEST(TetQuality, RegularTetrahedronIsOne) {
  const std::array<Vec3, 4> t = {Vec3{1, 1, 1}, Vec3{1, -1, -1}, Vec3{-1, 1, -1}, Vec3{-1, -1, 1}};
  const TetQuality q = s3d::kern::tet_quality(t[0], t[1], t[2], t[3]);
  EXPECT_NEAR(q.radius_ratio, 1.0, 1e-14);
  const double regular = std::acos(1.0 / 3.0) * 180.0 / M_PI;  // 70.5288 degrees
  EXPECT_NEAR(q.min_dihedral_deg, regular, 1e-12);
  EXPECT_NEAR(q.max_dihedral_deg, regular, 1e-12);
  // Either orientation, any translation and scale.
  const TetQuality mirrored = s3d::kern::tet_quality(t[1] * 1e-3, t[0] * 1e-3, t[2] * 1e-3, t[3] * 1e-3);
  EXPECT_NEAR(mirrored.radius_ratio, 1.0, 1e-12);
  EXPECT_NEAR(mirrored.min_dihedral_deg, regular, 1e-10);
}

TEST(TetQuality, CornerTetrahedronHasRightAngles) {
  const TetQuality q = s3d::kern::tet_quality({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1});
  EXPECT_NEAR(q.max_dihedral_deg, 90.0, 1e-12);  // the three edges at the corner
  EXPECT_NEAR(q.min_dihedral_deg, std::acos(1.0 / std::sqrt(3.0)) * 180.0 / M_PI, 1e-12);  // 54.7 degrees
  expect_matches({Vec3{0, 0, 0}, Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, 0, 1}});
}

TEST(TetQuality, SliversAreFlaggedAndStayFinite) {
  // Four points around a unit square, lifted by +h / -h alternately: radius-edge ratio ~ 0.7
  // (what TetGen's -q bounds) but a radius ratio ~ 1/h and dihedral angles near 0 and 180.
  for (double h : {1e-1, 1e-3, 1e-6, 1e-9}) {
    SCOPED_TRACE(h);
    const std::array<Vec3, 4> t = {Vec3{0, 0, h}, Vec3{1, 0, -h}, Vec3{1, 1, h}, Vec3{0, 1, -h}};
    const TetQuality q = s3d::kern::tet_quality(t[0], t[1], t[2], t[3]);
    EXPECT_TRUE(std::isfinite(q.radius_ratio));
    EXPECT_GT(q.radius_ratio, 0.1 / h);
    EXPECT_LT(q.min_dihedral_deg, 300 * h);
    EXPECT_GT(q.max_dihedral_deg, 180 - 400 * h);
    expect_matches(t, 1e-6);
  }
}

TEST(TetQuality, FlatTetrahedronHasNoQualityButNoNaN) {
  const TetQuality q = s3d::kern::tet_quality({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0});
  EXPECT_TRUE(std::isinf(q.radius_ratio));
  EXPECT_EQ(q.min_dihedral_deg, 0.0);
  EXPECT_EQ(q.max_dihedral_deg, 180.0);
  const TetQuality point = s3d::kern::tet_quality({1, 2, 3}, {1, 2, 3}, {1, 2, 3}, {1, 2, 3});
  EXPECT_TRUE(std::isinf(point.radius_ratio));
}

TEST(TetQuality, RandomTetrahedraMatchTheReference) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int checked = 0;
  for (int i = 0; i < 20000; ++i) {
    const double scale = std::pow(10.0, std::uniform_int_distribution<int>(-4, 2)(rng));
    std::array<Vec3, 4> t;
    for (Vec3& v : t) v = Vec3{u(rng), u(rng), u(rng)} * scale + Vec3{5, 5, 5} * scale;
    const double six_volume = dot(t[1] - t[0], cross(t[2] - t[0], t[3] - t[0]));
    if (std::abs(six_volume) < 1e-3 * scale * scale * scale) continue;  // references lose digits there
    expect_matches(t);
    ++checked;
  }
  EXPECT_GT(checked, 18000);
}

}  // namespace

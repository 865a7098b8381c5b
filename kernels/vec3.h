// Plain 3-vector for the kernels. Kernels work on values and flat arrays only (no engine types),
// so this is the one geometric type they share. Axes follow the paper: y is vertical (up).
#pragma once

#include <cmath>

namespace s3d::kern {

struct Vec3 {
  double x = 0.0, y = 0.0, z = 0.0;
};

// Three doubles, no padding: arrays of Vec3 are read as plain interleaved coordinates.
static_assert(sizeof(Vec3) == 24);

constexpr Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
constexpr Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
constexpr Vec3 operator-(Vec3 a) { return {-a.x, -a.y, -a.z}; }
constexpr Vec3 operator*(double s, Vec3 a) { return {s * a.x, s * a.y, s * a.z}; }
constexpr Vec3 operator*(Vec3 a, double s) { return {s * a.x, s * a.y, s * a.z}; }
constexpr Vec3& operator+=(Vec3& a, Vec3 b) { a = a + b; return a; }
constexpr Vec3& operator-=(Vec3& a, Vec3 b) { a = a - b; return a; }

constexpr double dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double norm(Vec3 a) { return std::sqrt(dot(a, a)); }
constexpr double norm2(Vec3 a) { return dot(a, a); }
inline Vec3 normalized(Vec3 a) {
  const double n = norm(a);
  return n > 0.0 ? (1.0 / n) * a : Vec3{};
}

// Products of the horizontal (x, z) projections, for the vertical-translation kernels. cross_xz is
// the signed double area of the projected pair; kernels only compare its sign and magnitude.
constexpr double cross_xz(Vec3 a, Vec3 b) { return a.x * b.z - a.z * b.x; }
constexpr double dot_xz(Vec3 a, Vec3 b) { return a.x * b.x + a.z * b.z; }
// Distance from the z axis, for the rotation kernels (plain sqrt: std::hypot's overflow guard is
// slow and never needed at grain scales).
inline double radius_xy(Vec3 a) { return std::sqrt(a.x * a.x + a.y * a.y); }

}  // namespace s3d::kern

// Tests for kern::triangle_normals (kernels/triangle_normals.h), the falling grain's normals
// after every turn.
//
// Why: the normals pick the faces that lead a sweep or a drop and give contacts their normal, so
// the batched loop must give the scalar reference's bits, normalized(cross(b - a, c - a)), on
// every instruction set: on random triangles at every scale and on degenerate ones (repeated
// corners, collinear corners, underflowing and overflowing cross products), where the normal is
// zero or not finite exactly as the scalar one is.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "kernels/triangle_normals.h"
#include "kernels/vec3.h"

namespace {

using s3d::kern::Isa;
using s3d::kern::Vec3;

Vec3 reference(const Vec3& a, const Vec3& b, const Vec3& c) { return s3d::kern::normalized(s3d::kern::cross(b - a, c - a)); }

bool same_bits(double x, double y) { return std::bit_cast<std::uint64_t>(x) == std::bit_cast<std::uint64_t>(y); }

void expect_reference_bits(const std::vector<Vec3>& points, const std::vector<std::uint32_t>& corners, Isa isa) {
  const std::size_t n = corners.size() / 3;
  std::vector<double> scratch(3 * n);
  std::vector<Vec3> normals(n);
  s3d::kern::triangle_normals(points.data(), corners.data(), n, scratch.data(), scratch.data() + n,
                              scratch.data() + 2 * n, normals.data(), isa);
  for (std::size_t t = 0; t < n; ++t) {
    const Vec3 want = reference(points[corners[3 * t]], points[corners[3 * t + 1]], points[corners[3 * t + 2]]);
    ASSERT_TRUE(same_bits(normals[t].x, want.x) && same_bits(normals[t].y, want.y) && same_bits(normals[t].z, want.z))
        << "triangle " << t << " isa " << int(isa) << ": " << normals[t].x << " " << normals[t].y << " "
        << normals[t].z << " vs " << want.x << " " << want.y << " " << want.z;
  }
}

std::vector<Isa> isas() {
  std::vector<Isa> v;
  for (const Isa isa : s3d::kern::kAllIsas)
    if (s3d::kern::cpu_has(isa)) v.push_back(isa);
  return v;
}

TEST(TriangleNormals, RandomTrianglesGiveTheScalarBitsOnEveryIsa) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (double scale : {1e-6, 0.3, 1.0, 1e3}) {
    std::vector<Vec3> points(200);
    for (Vec3& p : points) p = {scale * u(rng), scale * u(rng), scale * u(rng)};
    std::vector<std::uint32_t> corners;
    // 1001 triangles: not a multiple of any lane count, so the loops' tails run too.
    for (int t = 0; t < 1001; ++t)
      for (int k = 0; k < 3; ++k) corners.push_back(static_cast<std::uint32_t>(rng() % points.size()));
    for (Isa isa : isas()) expect_reference_bits(points, corners, isa);
  }
}

TEST(TriangleNormals, DegenerateTrianglesGiveTheScalarBitsOnEveryIsa) {
  const std::vector<Vec3> points = {{0, 0, 0},    {1, 0, 0},      {2, 0, 0},       {0, 1, 0},
                                    {1e-300, 0, 0}, {0, 1e-300, 0}, {1e200, 0, 0},  {0, 1e200, 0},
                                    {0.5, 0.5, 0.5}};
  // Repeated corners, collinear corners, underflowing and overflowing cross products, and one
  // ordinary triangle between them.
  const std::vector<std::uint32_t> corners = {0, 0, 0, 0, 1, 1, 0, 1, 2, 0, 4, 5, 0, 6, 7, 0, 1, 3, 3, 8, 8, 1, 2, 0, 0, 3, 8};
  for (Isa isa : isas()) expect_reference_bits(points, corners, isa);
  std::vector<double> scratch(27);
  std::vector<Vec3> normals(9);
  s3d::kern::triangle_normals(points.data(), corners.data(), 9, scratch.data(), scratch.data() + 9, scratch.data() + 18,
                              normals.data(), s3d::kern::best_isa());
  EXPECT_EQ(normals[0].x, 0.0);  // a point: no normal
  EXPECT_EQ(normals[5].z, 1.0);  // the ordinary one, up
}

}  // namespace

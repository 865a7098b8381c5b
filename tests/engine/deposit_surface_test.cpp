// The deposit's surface (engine/settle/deposit_surface.h), against heights known by construction:
// an axis-aligned box grain (flat top, vertical sides seen edge-on), a tilted plane, a grain across
// the periodic seam, and the count of cells at or above a level against a recount of the heights.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "deposit_surface.h"

namespace s3d {
namespace {

struct Mesh {
  std::vector<double> x, y, z;
  std::vector<Triangle> triangles;
};

// The box [lo, hi] as 12 triangles (orientation does not matter to the surface).
Mesh box_grain(const double lo[3], const double hi[3]) {
  Mesh m;
  for (int c = 0; c < 8; ++c) {
    m.x.push_back(c & 1 ? hi[0] : lo[0]);
    m.y.push_back(c & 2 ? hi[1] : lo[1]);
    m.z.push_back(c & 4 ? hi[2] : lo[2]);
  }
  const std::uint32_t faces[6][4] = {{0, 1, 3, 2}, {4, 6, 7, 5}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
  for (const auto& f : faces) {
    m.triangles.push_back({{f[0], f[1], f[2]}});
    m.triangles.push_back({{f[0], f[2], f[3]}});
  }
  return m;
}

void add(DepositSurface& s, const Mesh& m) { s.add(m.x, m.y, m.z, m.triangles); }

double centre(std::size_t i, double h) { return (static_cast<double>(i) + 0.5) * h; }

TEST(DepositSurface, ABoxGrainRaisesTheCellsUnderItsTopFace) {
  DepositSurface s(0.0, 0.0, 1.0, 1.0, 0.0, 0.1, false);
  ASSERT_EQ(s.cells_x(), 10u);
  ASSERT_EQ(s.cells_z(), 10u);
  const double lo[3] = {0.22, 0.0, 0.31}, hi[3] = {0.58, 0.4, 0.77};
  add(s, box_grain(lo, hi));
  for (std::size_t k = 0; k < 10; ++k)
    for (std::size_t i = 0; i < 10; ++i) {
      const bool under = centre(i, 0.1) > lo[0] && centre(i, 0.1) < hi[0] && centre(k, 0.1) > lo[2] &&
                         centre(k, 0.1) < hi[2];
      EXPECT_DOUBLE_EQ(s.height(i, k), under ? 0.4 : 0.0) << i << " " << k;
    }
}

TEST(DepositSurface, ATiltedFaceGivesItsPlaneAndEdgeOnFacesNothing) {
  DepositSurface s(0.0, 0.0, 1.0, 1.0, -1.0, 0.05, false);
  // One triangle covering the box, y = 0.3 x + 0.1 z + 0.2; a vertical one above it (edge-on).
  Mesh m;
  m.x = {-0.1, 2.5, -0.1, 0.5, 0.5, 0.5};
  m.z = {-0.1, -0.1, 2.5, 0.0, 1.0, 0.5};
  m.y = {0.0, 0.0, 0.0, 5.0, 5.0, 9.0};
  for (int v = 0; v < 3; ++v) m.y[v] = 0.3 * m.x[v] + 0.1 * m.z[v] + 0.2;
  m.triangles = {{{0, 1, 2}}, {{3, 4, 5}}};
  add(s, m);
  for (std::size_t k = 0; k < s.cells_z(); ++k)
    for (std::size_t i = 0; i < s.cells_x(); ++i) {
      const double h = s.height(i, k);
      ASSERT_TRUE(std::isfinite(h));
      EXPECT_NEAR(h, 0.3 * centre(i, 0.05) + 0.1 * centre(k, 0.05) + 0.2, 1e-12) << i << " " << k;
    }
}

TEST(DepositSurface, PeriodicSidesWrapAGrainAcrossTheSeamAndWallsCutIt) {
  const double lo[3] = {0.86, 0.0, 0.42}, hi[3] = {1.24, 0.5, 0.58};
  for (bool periodic : {true, false}) {
    DepositSurface s(0.0, 0.0, 1.0, 1.0, 0.0, 0.1, periodic);
    add(s, box_grain(lo, hi));
    for (std::size_t i = 0; i < 10; ++i) {
      const double c = centre(i, 0.1);
      const bool under = c > lo[0] || (periodic && c + 1.0 < hi[0]);
      EXPECT_DOUBLE_EQ(s.height(i, 4), under ? 0.5 : 0.0) << (periodic ? "periodic " : "walls ") << i;
      EXPECT_EQ(s.height(i, 3), 0.0);
    }
  }
}

TEST(DepositSurface, CellsAtOrAboveALevelAreCountedAsTheyCrossIt) {
  DepositSurface s(-1.0, 2.0, 2.0, 3.0, 0.5, 0.07, true);
  s.set_level(0.9);
  EXPECT_EQ(s.cells_at_or_above(), 0u);
  EXPECT_FALSE(s.reached(0.5));
  // Grains of random boxes; after each, the kept count equals a recount of the heights.
  std::uint64_t state = 12345;
  const auto uniform = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) * 0x1.0p-53;
  };
  for (int g = 0; g < 200; ++g) {
    const double x = -1.0 + 2.0 * uniform(), z = 2.0 + 3.0 * uniform(), w = 0.1 + 0.3 * uniform();
    const double lo[3] = {x, 0.5, z}, hi[3] = {x + w, 0.5 + 0.8 * uniform(), z + w};
    add(s, box_grain(lo, hi));
    std::size_t recount = 0;
    for (std::size_t k = 0; k < s.cells_z(); ++k)
      for (std::size_t i = 0; i < s.cells_x(); ++i) recount += s.height(i, k) >= 0.9;
    ASSERT_EQ(s.cells_at_or_above(), recount) << "after grain " << g;
    EXPECT_EQ(s.reached(0.5), 2 * recount >= s.cell_count());
  }
  s.set_level(0.5);
  EXPECT_EQ(s.cells_at_or_above(), s.cell_count());
  EXPECT_TRUE(s.reached(1.0));
}

}  // namespace
}  // namespace s3d

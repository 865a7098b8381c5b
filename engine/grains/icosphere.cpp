#include "icosphere.h"

#include <cassert>
#include <cmath>
#include <map>
#include <stdexcept>

namespace s3d {

Icosphere make_icosphere(int refinement) {
  if (refinement < 0 || refinement > kMaxRefinement)
    throw std::invalid_argument("refinement outside 0-5");
  Icosphere ico;
  // The 12 nodes are the cyclic permutations of (0, +-1, +-phi), which lie on a sphere of radius
  // sqrt(1 + phi^2); dividing by it puts them on the unit sphere.
  const double phi = 0.5 * (1.0 + std::sqrt(5.0));
  const double k = 1.0 / std::sqrt(1.0 + phi * phi);
  const double a = k, b = phi * k;
  ico.vertices = {{-a, b, 0},  {a, b, 0},  {-a, -b, 0}, {a, -b, 0}, {0, -a, b},  {0, a, b},
                  {0, -a, -b}, {0, a, -b}, {b, 0, -a},  {b, 0, a},  {-b, 0, -a}, {-b, 0, a}};
  std::vector<Triangle> tris = {
      {{0, 11, 5}}, {{0, 5, 1}},  {{0, 1, 7}},   {{0, 7, 10}}, {{0, 10, 11}},
      {{1, 5, 9}},  {{5, 11, 4}}, {{11, 10, 2}}, {{10, 7, 6}}, {{7, 1, 8}},
      {{3, 9, 4}},  {{3, 4, 2}},  {{3, 2, 6}},   {{3, 6, 8}},  {{3, 8, 9}},
      {{4, 9, 5}},  {{2, 4, 11}}, {{6, 2, 10}},  {{8, 6, 7}},  {{9, 8, 1}}};

  for (int level = 0; level < refinement; ++level) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> midpoint;
    auto mid = [&](std::uint32_t i, std::uint32_t j) {
      const auto key = std::minmax(i, j);
      const auto [it, inserted] =
          midpoint.emplace(std::pair{key.first, key.second},
                           static_cast<std::uint32_t>(ico.vertices.size()));
      if (inserted) {
        // Section 3: the midpoint lies inside the sphere; normalising pushes it to the surface.
        ico.vertices.push_back(kern::normalized(0.5 * (ico.vertices[i] + ico.vertices[j])));
      }
      return it->second;
    };
    std::vector<Triangle> next;
    next.reserve(tris.size() * 4);
    for (const Triangle& t : tris) {
      const std::uint32_t ab = mid(t.v[0], t.v[1]), bc = mid(t.v[1], t.v[2]),
                          ca = mid(t.v[2], t.v[0]);
      next.push_back({{t.v[0], ab, ca}});
      next.push_back({{t.v[1], bc, ab}});
      next.push_back({{t.v[2], ca, bc}});
      next.push_back({{ab, bc, ca}});
    }
    tris = std::move(next);
  }
  ico.topology.vertex_count = static_cast<std::uint32_t>(ico.vertices.size());
  ico.topology.triangles = std::move(tris);
  [[maybe_unused]] const bool closed = ico.topology.build_edges();
  assert(closed);
  return ico;
}

}  // namespace s3d

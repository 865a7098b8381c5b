#include "topology.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace s3d {

bool Topology::build_edges() {
  // Directed half-edges (a, b) with their triangle; a closed oriented mesh has each undirected edge
  // exactly once in each direction.
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> half;
  for (std::uint32_t t = 0; t < triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = triangles[t].v[k], b = triangles[t].v[(k + 1) % 3];
      if (a == b || !half.emplace(std::pair{a, b}, t).second) return false;
    }
  }
  edges.clear();
  triangle_edges.assign(triangles.size(), {0, 0, 0});
  std::vector<int> filled(triangles.size(), 0);
  for (const auto& [ab, t] : half) {
    const auto [a, b] = ab;
    if (a > b) continue;
    const auto twin = half.find({b, a});
    if (twin == half.end()) return false;
    const auto id = static_cast<std::uint32_t>(edges.size());
    edges.push_back({{a, b}, {t, twin->second}});
    triangle_edges[t][filled[t]++] = id;
    triangle_edges[twin->second][filled[twin->second]++] = id;
  }
  triangle_edge_corners.assign(triangles.size(), {});
  for (std::size_t t = 0; t < triangles.size(); ++t)
    for (int k = 0; k < filled[t]; ++k) {
      const Edge& e = edges[triangle_edges[t][k]];
      auto corner = [&](std::uint32_t v) {
        return static_cast<std::uint8_t>(triangles[t].v[0] == v ? 0 : triangles[t].v[1] == v ? 1 : 2);
      };
      triangle_edge_corners[t][k] = {corner(e.v[0]), corner(e.v[1])};
    }
  return edges.size() * 2 == triangles.size() * 3;
}

MeshProperties compute_properties(std::span<const Vec3> vertices, const Topology& topology) {
  MeshProperties p;
  // Signed tetrahedra against the origin: V = sum(a . (b x c)) / 6 and the centroid is the
  // volume-weighted mean of the tetrahedra's centroids (a + b + c + 0) / 4. The reference point
  // is the vertex mean, to keep the terms small for grains far from the origin.
  Vec3 ref{};
  for (const Vec3& v : vertices) ref += v;
  ref = (1.0 / static_cast<double>(vertices.size())) * ref;
  double six_volume = 0.0;
  Vec3 moment{};
  double double_area = 0.0;
  for (const Triangle& t : topology.triangles) {
    const Vec3 a = vertices[t.v[0]] - ref, b = vertices[t.v[1]] - ref, c = vertices[t.v[2]] - ref;
    const double w = kern::dot(a, kern::cross(b, c));
    six_volume += w;
    moment += w * (a + b + c);
    double_area += kern::norm(kern::cross(b - a, c - a));
  }
  p.volume = six_volume / 6.0;
  p.area = 0.5 * double_area;
  p.centroid = ref + (1.0 / (4.0 * six_volume)) * moment;
  return p;
}

double max_vertex_distance(std::span<const Vec3> vertices) {
  double best2 = 0.0;
  const std::size_t n = vertices.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 a = vertices[i];
    double row = 0.0;
    for (std::size_t j = i + 1; j < n; ++j) row = std::max(row, kern::norm2(vertices[j] - a));
    best2 = std::max(best2, row);
  }
  return std::sqrt(best2);
}

}  // namespace s3d

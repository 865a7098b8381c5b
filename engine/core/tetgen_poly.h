// A piecewise linear complex as TetGen reads it, and the one writer of TetGen's .poly format:
// `export --format poly --raw` (the grains' surfaces as they are) and the PLC the mesher hands
// TetGen (contacts cleaned up, the box around) are both written by tetgen_poly_text.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace s3d {

// Flat arrays, indices from 0 (the file numbers from 1).
struct PolyComplex {
  std::vector<double> points;             // x, y, z per node
  std::vector<std::uint64_t> facet_start;  // facet f's nodes: facet_nodes[facet_start[f], facet_start[f + 1])
  std::vector<std::uint64_t> facet_nodes;
  std::vector<int> facet_marker;           // per facet
  std::vector<double> regions;             // x, y, z, attribute per region point (no volume bound)

  std::size_t node_count() const { return points.size() / 3; }
  std::size_t facet_count() const { return facet_marker.size(); }
  std::size_t region_count() const { return regions.size() / 4; }
  // Appends a one-polygon facet.
  template <class Nodes>
  void add_facet(const Nodes& nodes, int marker) {
    if (facet_start.empty()) facet_start.push_back(0);
    for (auto n : nodes) facet_nodes.push_back(static_cast<std::uint64_t>(n));
    facet_start.push_back(facet_nodes.size());
    facet_marker.push_back(marker);
  }
};

// The comment lines of the file: a header (its lines each starting with "# ") and the titles of
// its four parts, each a whole line "# ...\n".
struct PolyComments {
  std::string header, nodes, facets, holes, regions;
};

std::string tetgen_poly_text(const PolyComplex& plc, const PolyComments& comments);

}  // namespace s3d

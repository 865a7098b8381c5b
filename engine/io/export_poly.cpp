#include <array>

#include "atomic_file.h"
#include "settle3d/geometry_exports.h"
#include "tetgen_poly.h"

namespace s3d {

void write_poly(const Pack& pack, const std::filesystem::path& path) {
  PolyComplex plc;
  plc.points = pack.vertices;
  plc.facet_nodes.reserve(3 * pack.triangle_count());
  plc.facet_start.reserve(pack.triangle_count() + 1);
  plc.facet_marker.reserve(pack.triangle_count());
  for (std::size_t g = 0; g < pack.grains.size(); ++g) {
    const std::uint64_t base = pack.grains[g].first_vertex;
    for (const auto& t : pack.triangles_of(g))
      plc.add_facet(std::array<std::uint64_t, 3>{base + t[0], base + t[1], base + t[2]}, static_cast<int>(g + 1));
    const auto& c = pack.grains[g].cg;
    plc.regions.insert(plc.regions.end(), {c[0], c[1], c[2], static_cast<double>(g + 1)});
  }
  const PolyComments comments{
      "# settle3d pack as a TetGen piecewise linear complex (units mm, y up)\n",
      "# Part 1 - node list: <count> <dimension> <attributes> <boundary markers>\n",
      "# Part 2 - facet list: <count> <boundary markers>; each facet: 1 polygon, 0 holes, marker = grain id + 1\n",
      "# Part 3 - hole list\n", "# Part 4 - region list: <id> <x> <y> <z> <attribute = grain id + 1> <max volume>\n"};
  write_file_atomically(path, tetgen_poly_text(plc, comments));
}

}  // namespace s3d

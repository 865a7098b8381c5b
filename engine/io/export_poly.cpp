#include "atomic_file.h"
#include "settle3d/exports.h"
#include "text_format.h"

namespace s3d {

void write_poly(const Pack& pack, const std::filesystem::path& path) {
  const std::size_t n = pack.grains.size();
  const unsigned long long nodes = pack.vertices.size() / 3;
  std::string out = "# settle3d pack as a TetGen piecewise linear complex (units mm, y up)\n";
  out += "# Part 1 - node list: <count> <dimension> <attributes> <boundary markers>\n";
  append_number(out, nodes);
  out += " 3 0 0\n";
  unsigned long long id = 1;
  for (std::size_t g = 0; g < n; ++g) {
    for (std::uint32_t i = 0; i < pack.vertex_count(g); ++i, ++id) {
      const auto v = pack.vertex(g, i);
      append_number(out, id);
      for (int k = 0; k < 3; ++k) {
        out += ' ';
        append_number(out, v[k]);
      }
      out += '\n';
    }
  }
  out += "# Part 2 - facet list: <count> <boundary markers>; each facet: 1 polygon, 0 holes, marker = grain id + 1\n";
  append_number(out, static_cast<unsigned long long>(pack.triangle_count()));
  out += " 1\n";
  for (std::size_t g = 0; g < n; ++g) {
    const unsigned long long base = 1 + pack.grains[g].first_vertex;
    for (const auto& t : pack.triangles_of(g)) {
      out += "1 0 ";
      append_number(out, static_cast<unsigned long long>(g + 1));
      out += "\n3";
      for (int k = 0; k < 3; ++k) {
        out += ' ';
        append_number(out, base + t[k]);
      }
      out += '\n';
    }
  }
  out += "# Part 3 - hole list\n0\n";
  out += "# Part 4 - region list: <id> <x> <y> <z> <attribute = grain id + 1> <max volume>\n";
  append_number(out, static_cast<unsigned long long>(n));
  out += '\n';
  for (std::size_t g = 0; g < n; ++g) {
    append_number(out, static_cast<unsigned long long>(g + 1));
    for (int k = 0; k < 3; ++k) {
      out += ' ';
      append_number(out, pack.grains[g].cg[k]);
    }
    out += ' ';
    append_number(out, static_cast<unsigned long long>(g + 1));
    out += " -1\n";
  }
  write_file_atomically(path, out);
}

}  // namespace s3d

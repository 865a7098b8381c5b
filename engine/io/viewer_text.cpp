#include "viewer_text.h"

#include <array>

#include "settle3d/geometry_exports.h"
#include "text_format.h"

namespace s3d {

void PointText::format(const Pack& pack, std::size_t grain) {
  text_.clear();
  end_.clear();
  for (std::uint32_t i = 0; i < pack.vertex_count(grain); ++i) {
    append_xyz(text_, pack.vertex(grain, i));
    end_.push_back(static_cast<std::uint32_t>(text_.size()));
  }
}

std::string obj_header(const Pack& pack) {
  std::string header = "# settle3d pack: ";
  append_number(header, static_cast<unsigned long long>(pack.grains.size()));
  header += " grains, seed ";
  append_number(header, static_cast<unsigned long long>(pack.scene.seed));
  header += ", units mm, y up\n";
  return header;
}

std::vector<unsigned long long> obj_first_vertices(const Pack& pack) {
  std::vector<unsigned long long> first(pack.grains.size() + 1, 1);
  for (std::size_t g = 0; g < pack.grains.size(); ++g) first[g + 1] = first[g] + pack.vertex_count(g);
  return first;
}

void append_obj_grain(std::string& out, const Pack& pack, std::size_t grain, unsigned long long first_vertex,
                      const PointText& points) {
  out += "o grain_";
  append_number(out, static_cast<unsigned long long>(grain));
  out += '\n';
  for (std::size_t i = 0; i < points.size(); ++i) append_joined(out, "v ", points.point(i), "\n");
  for (const auto& t : pack.triangles_of(grain))
    append_index_line(out, "f ", {first_vertex + t[0], first_vertex + t[1], first_vertex + t[2]}, " ", "\n");
}

std::string vrml_header() { return "#VRML V2.0 utf8\n# settle3d pack, units mm, y up\n"; }

void append_vrml_grain(std::string& out, const Pack& pack, std::size_t grain, const PointText& points) {
  const auto c = type_colour(pack.scene.grains[pack.grains[grain].kind].type);
  out += "DEF grain_";
  append_number(out, static_cast<unsigned long long>(grain));
  out += " Shape {\n  appearance Appearance { material Material { diffuseColor ";
  for (int k = 0; k < 3; ++k) {
    append_number(out, c[k]);
    out += k < 2 ? " " : " } }\n";
  }
  out += "  geometry IndexedFaceSet {\n    solid TRUE\n    ccw TRUE\n    coord Coordinate { point [\n";
  for (std::size_t i = 0; i < points.size(); ++i) append_joined(out, "      ", points.point(i), ",\n");
  out += "    ] }\n    coordIndex [\n";
  for (const auto& t : pack.triangles_of(grain))
    append_index_line(out, "      ", {t[0], t[1], t[2]}, ", ", ", -1,\n");
  out += "    ]\n  }\n}\n";
}

}  // namespace s3d

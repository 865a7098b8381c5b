#include "atomic_file.h"
#include "grain_text.h"
#include "settle3d/exports.h"
#include "text_format.h"

namespace s3d {

std::array<double, 3> type_colour(const std::string& type) {
  if (type == "quartz") return {0.86, 0.84, 0.78};    // clear to milky grey
  if (type == "feldspar") return {0.90, 0.62, 0.52};  // pink potassium feldspar
  if (type == "mica") return {0.78, 0.66, 0.28};      // golden muscovite/biotite
  return {0.6, 0.6, 0.6};
}

void write_vrml(const Pack& pack, const std::filesystem::path& path) {
  const std::vector<std::string> text = format_grains(pack.grains.size(), "#VRML V2.0 utf8\n# settle3d pack, units mm, y up\n",
                                        [&](std::string& out, std::size_t g) {
    const auto c = type_colour(pack.scene.grains[pack.grains[g].kind].type);
    out += "DEF grain_";
    append_number(out, static_cast<unsigned long long>(g));
    out += " Shape {\n  appearance Appearance { material Material { diffuseColor ";
    for (int k = 0; k < 3; ++k) {
      append_number(out, c[k]);
      out += k < 2 ? " " : " } }\n";
    }
    out += "  geometry IndexedFaceSet {\n    solid TRUE\n    ccw TRUE\n    coord Coordinate { point [\n";
    for (std::uint32_t i = 0; i < pack.vertex_count(g); ++i) {
      const auto v = pack.vertex(g, i);
      out += "      ";
      append_number(out, v[0]);
      out += ' ';
      append_number(out, v[1]);
      out += ' ';
      append_number(out, v[2]);
      out += ",\n";
    }
    out += "    ] }\n    coordIndex [\n";
    for (const auto& t : pack.triangles_of(g)) {
      out += "      ";
      for (int k = 0; k < 3; ++k) {
        append_number(out, static_cast<unsigned long long>(t[k]));
        out += ", ";
      }
      out += "-1,\n";
    }
    out += "    ]\n  }\n}\n";
  });
  write_file_atomically(path, text);
}

}  // namespace s3d

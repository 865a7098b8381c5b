#include "atomic_file.h"
#include "settle3d/exports.h"
#include "text_format.h"

namespace s3d {

void write_obj(const Pack& pack, const std::filesystem::path& path) {
  std::string out;
  out.reserve(pack.vertices.size() * 12 + pack.triangle_count() * 24);
  out += "# settle3d pack: ";
  append_number(out, static_cast<unsigned long long>(pack.grains.size()));
  out += " grains, seed ";
  append_number(out, static_cast<unsigned long long>(pack.scene.seed));
  out += ", units mm, y up\n";
  unsigned long long base = 1;
  for (std::size_t g = 0; g < pack.grains.size(); ++g) {
    out += "o grain_";
    append_number(out, static_cast<unsigned long long>(g));
    out += '\n';
    for (std::uint32_t i = 0; i < pack.vertex_count(g); ++i) {
      const auto v = pack.vertex(g, i);
      out += "v ";
      append_number(out, v[0]);
      out += ' ';
      append_number(out, v[1]);
      out += ' ';
      append_number(out, v[2]);
      out += '\n';
    }
    for (const auto& t : pack.triangles_of(g)) {
      out += "f ";
      append_number(out, base + t[0]);
      out += ' ';
      append_number(out, base + t[1]);
      out += ' ';
      append_number(out, base + t[2]);
      out += '\n';
    }
    base += pack.vertex_count(g);
  }
  write_file_atomically(path, out);
}

}  // namespace s3d

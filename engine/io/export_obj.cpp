#include <vector>

#include "atomic_file.h"
#include "grain_text.h"
#include "settle3d/exports.h"
#include "text_format.h"

namespace s3d {

void write_obj(const Pack& pack, const std::filesystem::path& path) {
  std::string header = "# settle3d pack: ";
  append_number(header, static_cast<unsigned long long>(pack.grains.size()));
  header += " grains, seed ";
  append_number(header, static_cast<unsigned long long>(pack.scene.seed));
  header += ", units mm, y up\n";
  // OBJ indices count vertices from 1 over the whole file: where each grain's start.
  std::vector<unsigned long long> base(pack.grains.size() + 1, 1);
  for (std::size_t g = 0; g < pack.grains.size(); ++g) base[g + 1] = base[g] + pack.vertex_count(g);
  const std::vector<std::string> text = format_grains(pack.grains.size(), std::move(header), [&](std::string& out, std::size_t g) {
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
      append_number(out, base[g] + t[0]);
      out += ' ';
      append_number(out, base[g] + t[1]);
      out += ' ';
      append_number(out, base[g] + t[2]);
      out += '\n';
    }
  });
  write_file_atomically(path, text);
}

}  // namespace s3d

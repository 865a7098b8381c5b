#include <vector>

#include "grain_text.h"
#include "settle3d/geometry_exports.h"
#include "viewer_text.h"

namespace s3d {

void write_obj(const Pack& pack, const std::filesystem::path& path) {
  const std::vector<unsigned long long> first = obj_first_vertices(pack);
  write_grain_file(pack.grains.size(), path, obj_header(pack), [&](std::string& out, std::size_t g) {
    PointText points;
    points.format(pack, g);
    append_obj_grain(out, pack, g, first[g], points);
  });
}

}  // namespace s3d

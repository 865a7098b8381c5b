#include "grain_text.h"
#include "settle3d/geometry_exports.h"
#include "viewer_text.h"

namespace s3d {

std::array<double, 3> type_colour(const std::string& type) {
  if (type == "quartz") return {0.86, 0.84, 0.78};    // clear to milky grey
  if (type == "feldspar") return {0.90, 0.62, 0.52};  // pink potassium feldspar
  if (type == "mica") return {0.78, 0.66, 0.28};      // golden muscovite/biotite
  return {0.6, 0.6, 0.6};
}

void write_vrml(const Pack& pack, const std::filesystem::path& path) {
  write_grain_file(pack.grains.size(), path, vrml_header(), [&](std::string& out, std::size_t g) {
    PointText points;
    points.format(pack, g);
    append_vrml_grain(out, pack, g, points);
  });
}

// Both files from one pass over the grains, each point formatted once.
void write_viewer_files(const Pack& pack, const std::filesystem::path& obj, const std::filesystem::path& vrml,
                        const std::atomic<bool>* cancel) {
  const std::vector<unsigned long long> first = obj_first_vertices(pack);
  write_grain_files<2>(pack.grains.size(), {obj, vrml}, {obj_header(pack), vrml_header()},
                       [&](const std::array<std::string*, 2>& out, std::size_t g) {
                         PointText points;
                         points.format(pack, g);
                         append_obj_grain(*out[0], pack, g, first[g], points);
                         append_vrml_grain(*out[1], pack, g, points);
                       },
                       cancel);
}

}  // namespace s3d

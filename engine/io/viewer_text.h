// The grain text of the two viewer files (OBJ and VRML). Both list each grain's points with the
// same numbers, so a grain's coordinates are formatted once (PointText) and copied into either
// file; settle3d run writes both (write_viewer_files) and pays for the formatting, the bulk of
// the work, once.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "settle3d/pack.h"

namespace s3d {

// One grain's points as "x y z" in the shortest round-trip form, one after the other.
class PointText {
 public:
  void format(const Pack& pack, std::size_t grain);
  std::size_t size() const { return end_.size(); }
  std::string_view point(std::size_t i) const {
    const std::uint32_t begin = i == 0 ? 0 : end_[i - 1];
    return std::string_view(text_).substr(begin, end_[i] - begin);
  }

 private:
  std::string text_;
  std::vector<std::uint32_t> end_;
};

// OBJ: the header, where each grain's vertices start (indices are 1-based over the whole file),
// and one grain ("o", its "v" lines, its "f" lines).
std::string obj_header(const Pack& pack);
std::vector<unsigned long long> obj_first_vertices(const Pack& pack);
void append_obj_grain(std::string& out, const Pack& pack, std::size_t grain, unsigned long long first_vertex,
                      const PointText& points);

// VRML 2.0: the header and one grain (a Shape with its IndexedFaceSet).
std::string vrml_header();
void append_vrml_grain(std::string& out, const Pack& pack, std::size_t grain, const PointText& points);

}  // namespace s3d

// Pictures of a pack (like the paper's Fig. 10): ray traced with Embree, grains coloured by type,
// one light with shadows, the box drawn as a wire frame.
#pragma once

#include <filesystem>

#include "settle3d/pack.h"

namespace s3d {

struct RenderOptions {
  int width = 1200, height = 900;
  enum class View { iso, front, side, top } view = View::iso;
  bool shadows = true;
};

void render_pack(const Pack& pack, const RenderOptions& options, const std::filesystem::path& path);

}  // namespace s3d

// libFuzzer target: the scene parser (TOML text -> Scene, with every key checked). Shape files
// named by a scene are not opened (ShapeFiles::skip): fuzz_shape_file reads those.
#include <cstddef>
#include <cstdint>
#include <string>

#include "settle3d/errors.h"
#include "settle3d/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const s3d::Scene scene = s3d::parse_scene(text, "fuzz.toml", s3d::ShapeFiles::skip);
    (void)s3d::layers_of(scene);
  } catch (const s3d::InputError&) {
  }
  return 0;
}

// libFuzzer target: the OBJ and STL readers (ASCII and binary) and the solid checks a scene's
// shape file goes through. The first byte picks the extension, the rest is the file.
#include <cstddef>
#include <cstdint>

#include "settle3d/errors.h"
#include "shape_mesh.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const auto path = s3d::fuzz::write_input(data[0] & 1 ? "shape.stl" : "shape.obj", data + 1, size - 1);
  try {
    for (const s3d::ShapeMesh& shape : s3d::read_shape_file(path)) {
      try {
        s3d::check_shape(shape, shape.origin);
      } catch (const s3d::ShapeError&) {
      }
    }
  } catch (const s3d::ShapeError&) {
  } catch (const s3d::InputError&) {
  }
  return 0;
}

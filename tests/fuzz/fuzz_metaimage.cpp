// libFuzzer target: the MetaImage reader (.mhd header and its raw data). The input is the header,
// a NUL byte, then the data file's bytes, written as image.raw beside it (the seed headers name
// it: ElementDataFile = image.raw); without a NUL, all of it is the header.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "settle3d/errors.h"
#include "settle3d/properties.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const void* nul = std::memchr(data, 0, size);
  const std::size_t header = nul ? static_cast<std::size_t>(static_cast<const std::uint8_t*>(nul) - data) : size;
  const auto mhd = s3d::fuzz::write_input("image.mhd", data, header);
  const std::size_t raw = nul ? size - header - 1 : 0;
  s3d::fuzz::write_input("image.raw", data + header + (nul ? 1 : 0), raw);
  try {
    (void)s3d::read_labelled_image(mhd);
  } catch (const s3d::InputError&) {
  }
  return 0;
}

// libFuzzer target: the pack reader (pack.s3d: header, scene text, records, vertices, checksum,
// then the geometry checks). A pack that reads is hashed and analysed, as `settle3d analyze`
// would: what the reader accepts must be safe to use.
#include <cstddef>
#include <cstdint>

#include "settle3d/analysis.h"
#include "settle3d/errors.h"
#include "settle3d/pack_file.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = s3d::fuzz::write_input("pack.s3d", data, size);
  try {
    const s3d::Pack pack = s3d::read_pack_file(path);
    (void)s3d::pack_hash(pack);
    if (pack.grains.size() <= 200) (void)s3d::analyze(pack);
  } catch (const s3d::InputError&) {
  }
  return 0;
}

// What the fuzz targets share: a fuzz input written to a scratch file (the readers take paths,
// as the command line does), and the rule every target checks. A reader may refuse an input
// only with the error type meant for the user (InputError, ShapeError: a clear message, exit 2
// on the command line); any other exception, a crash, a sanitizer report, a hang or an
// allocation beyond libFuzzer's limit is a finding (docs/validation.md, "Fuzzing").
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

namespace s3d::fuzz {

// A per-process scratch folder (libFuzzer's -jobs/-workers run several processes).
inline const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    const std::filesystem::path d = std::filesystem::temp_directory_path() / ("settle3d_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline std::filesystem::path write_input(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path p = scratch() / name;
  std::FILE* f = std::fopen(p.c_str(), "wb");
  if (!f) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return p;
}

}  // namespace s3d::fuzz

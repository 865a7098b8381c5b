// Text exports (OBJ, VRML, ...) formatted grain by grain in parallel: the grains are cut into
// fixed runs, each run is formatted into its own string on whatever thread is free, and the runs
// are written in grain order. The cut does not depend on the thread count, so the file is the same
// byte for byte however many threads format it.
#pragma once

#include <algorithm>
#include <cstddef>
#include <string>
#include <vector>

#include <tbb/parallel_for.h>

namespace s3d {

// header, then format(out, g) for g = 0 .. grains-1, in that order, as pieces to write one after
// the other (write_file_atomically). `format` appends grain g's text to `out` and must only read
// shared data.
template <class Format>
std::vector<std::string> format_grains(std::size_t grains, std::string header, const Format& format) {
  constexpr std::size_t kRun = 128;  // grains per run: enough text to amortise a task
  const std::size_t runs = (grains + kRun - 1) / kRun;
  std::vector<std::string> text(runs + 1);
  text[0] = std::move(header);
  tbb::parallel_for(std::size_t{0}, runs, [&](std::size_t r) {
    std::string& out = text[r + 1];
    const std::size_t begin = r * kRun, end = std::min(grains, (r + 1) * kRun);
    for (std::size_t g = begin; g < end; ++g) {
      format(out, g);
      // Room for the run at the first grain's size (and a tenth more), not growth by doubling.
      if (g == begin) out.reserve(out.size() * (end - begin) * 11 / 10);
    }
  });
  return text;
}

}  // namespace s3d

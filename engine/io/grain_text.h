// Text exports (OBJ, VRML, ...) formatted grain by grain in parallel: the grains are cut into
// fixed runs, each run is formatted into its own string on whatever thread is free, and the runs
// are joined in grain order. The cut does not depend on the thread count, so the file is the same
// byte for byte however many threads format it.
#pragma once

#include <algorithm>
#include <cstddef>
#include <string>
#include <vector>

#include <tbb/parallel_for.h>

namespace s3d {

// header + format(out, g) for g = 0 .. grains-1, in that order. `format` appends grain g's text
// to `out` and must only read shared data.
template <class Format>
std::string format_grains(std::size_t grains, std::string header, const Format& format) {
  constexpr std::size_t kRun = 128;  // grains per run: enough text to amortise a task
  const std::size_t runs = (grains + kRun - 1) / kRun;
  std::vector<std::string> text(runs);
  tbb::parallel_for(std::size_t{0}, runs, [&](std::size_t r) {
    for (std::size_t g = r * kRun, end = std::min(grains, (r + 1) * kRun); g < end; ++g) format(text[r], g);
  });
  std::size_t total = header.size();
  for (const std::string& t : text) total += t.size();
  header.reserve(total);
  for (const std::string& t : text) header += t;
  return header;
}

}  // namespace s3d

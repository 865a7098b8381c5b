// What TetGen printed, cut down to what explains a failure: its last lines that say something
// (not blank, not a banner of '*', '=', '-' or '!'), at most `count`, joined by " / ". TetGen 1.5
// ends a failed run with lines like "Assertion failed: ...", "BUG Report! ..." and its advice;
// tetgen_run.cpp captures TetGen's output in the child process and adds these lines to the
// attempt's message, so none of it reaches the terminal (docs/cli.md, "mesh").
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace s3d {

inline std::string tetgen_last_lines(std::string_view text, std::size_t count = 3) {
  std::vector<std::string_view> lines;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    start = end + 1;
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string_view::npos) continue;
    line.remove_prefix(first);
    line = line.substr(0, line.find_last_not_of(" \t\r") + 1);
    if (line.find_first_not_of("-=*!. \t") == std::string_view::npos) continue;
    lines.push_back(line);
  }
  std::string out;
  for (std::size_t k = lines.size() > count ? lines.size() - count : 0; k < lines.size(); ++k) {
    if (!out.empty()) out += " / ";
    out += lines[k];
  }
  return out;
}

}  // namespace s3d

// Number formatting for exports and reports: shortest round-trip decimal form (std::to_chars), so
// files are exact, compact, and identical for identical packs.
#pragma once

#include <charconv>
#include <string>

namespace s3d {

inline void append_number(std::string& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

inline void append_number(std::string& out, unsigned long long v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

}  // namespace s3d

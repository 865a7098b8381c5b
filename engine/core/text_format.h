// Number formatting for exports and reports: shortest round-trip decimal form (std::to_chars), so
// files are exact, compact, and identical for identical packs.
#pragma once

#include <array>
#include <charconv>
#include <cstdio>
#include <string>
#include <string_view>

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

// x, y and z, space-separated, with one size check for the three instead of one per piece: the
// exports' points, the bulk of their text.
inline void append_xyz(std::string& out, const std::array<double, 3>& v) {
  constexpr std::size_t kNumber = 24;  // the longest shortest-form double: -d.ddddddddddddddddde-ddd
  const std::size_t at = out.size();
  out.resize(at + 3 * (kNumber + 1));
  char* p = out.data() + at;
  char* const end = out.data() + out.size();
  for (int k = 0; k < 3; ++k) {
    if (k > 0) *p++ = ' ';
    p = std::to_chars(p, end, v[k]).ptr;
  }
  out.resize(static_cast<std::size_t>(p - out.data()));
}

// `before`, the three indices separated by `separator`, and `after`, with one size check.
inline void append_index_line(std::string& out, std::string_view before, const std::array<unsigned long long, 3>& i,
                              std::string_view separator, std::string_view after) {
  constexpr std::size_t kNumber = 20;  // the longest unsigned 64-bit number
  const std::size_t at = out.size();
  out.resize(at + before.size() + 3 * kNumber + 2 * separator.size() + after.size());
  char* p = out.data() + at;
  char* const end = out.data() + out.size();
  p += before.copy(p, before.size());
  for (int k = 0; k < 3; ++k) {
    if (k > 0) p += separator.copy(p, separator.size());
    p = std::to_chars(p, end, i[k]).ptr;
  }
  p += after.copy(p, after.size());
  out.resize(static_cast<std::size_t>(p - out.data()));
}

// a, b and c one after the other, with one size check.
inline void append_joined(std::string& out, std::string_view a, std::string_view b, std::string_view c) {
  const std::size_t at = out.size();
  out.resize(at + a.size() + b.size() + c.size());
  char* p = out.data() + at;
  p += a.copy(p, a.size());
  p += b.copy(p, b.size());
  c.copy(p, c.size());
}

// Three significant digits ("0.00401", "1.5e-05"), for sizes and tolerances in messages.
inline std::string three_digits(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", v);
  return text;
}

}  // namespace s3d

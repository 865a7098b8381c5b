// Little-endian binary appenders for the binary file writers (VTK XML appended data, PLY).
#pragma once

#include <bit>
#include <cstdint>
#include <string>

namespace s3d {

inline void append_le(std::string& out, std::uint64_t bits, int bytes) {
  for (int k = 0; k < bytes; ++k) out += static_cast<char>((bits >> (8 * k)) & 0xFF);
}
inline void append_value(std::string& out, std::int32_t v) { append_le(out, static_cast<std::uint32_t>(v), 4); }
inline void append_value(std::string& out, std::int64_t v) { append_le(out, static_cast<std::uint64_t>(v), 8); }
inline void append_value(std::string& out, double v) { append_le(out, std::bit_cast<std::uint64_t>(v), 8); }
inline void append_value(std::string& out, float v) { append_le(out, std::bit_cast<std::uint32_t>(v), 4); }

}  // namespace s3d

#pragma once

namespace s3d {
inline constexpr const char* kVersion = "0.1.0";
}  // namespace s3d

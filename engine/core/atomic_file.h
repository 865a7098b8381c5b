// Files are written to a temporary name beside the target and renamed over it only when complete,
// so an interrupted or failed write never leaves a half-written file or destroys an older one.
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <string_view>

namespace s3d {

// Writes `content` to `path` atomically (temporary file + rename). Throws std::runtime_error with
// the path and the reason on failure; the temporary file is removed.
void write_file_atomically(const std::filesystem::path& path, std::string_view content);
// The same for content in pieces, written one after the other (no copy into one string).
void write_file_atomically(const std::filesystem::path& path, std::span<const std::string> pieces);

}  // namespace s3d

#include "atomic_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace s3d {

namespace {

void write_views_atomically(const std::filesystem::path& path, std::span<const std::string_view> pieces) {
  // Hidden sibling in the same folder, so the rename stays on one file system.
  std::string name = path.filename().string();
  name.insert(0, 1, '.');
  name += ".tmp";
  name += std::to_string(::getpid());
  const std::filesystem::path tmp = path.parent_path() / name;
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw std::runtime_error(path.string() + ": cannot write: " + std::strerror(errno));
  bool ok = true;
  for (const std::string_view piece : pieces) ok = ok && std::fwrite(piece.data(), 1, piece.size(), f) == piece.size();
  ok = ok && std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
  const int err = errno;
  if (std::fclose(f) != 0 || !ok) {
    std::remove(tmp.c_str());
    throw std::runtime_error(path.string() + ": cannot write: " + std::strerror(ok ? errno : err));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw std::runtime_error(path.string() + ": cannot replace: " + ec.message());
  }
}

}  // namespace

void write_file_atomically(const std::filesystem::path& path, std::string_view content) {
  write_views_atomically(path, std::span<const std::string_view>(&content, 1));
}

void write_file_atomically(const std::filesystem::path& path, std::span<const std::string> pieces) {
  std::vector<std::string_view> views(pieces.begin(), pieces.end());
  write_views_atomically(path, views);
}

}  // namespace s3d

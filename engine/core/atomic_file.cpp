#include "atomic_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

namespace s3d {

void write_file_atomically(const std::filesystem::path& path, std::string_view content) {
  // Hidden sibling in the same folder, so the rename stays on one file system.
  std::string name = path.filename().string();
  name.insert(0, 1, '.');
  name += ".tmp";
  name += std::to_string(::getpid());
  const std::filesystem::path tmp = path.parent_path() / name;
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw std::runtime_error(path.string() + ": cannot write: " + std::strerror(errno));
  const bool ok = std::fwrite(content.data(), 1, content.size(), f) == content.size() &&
                  std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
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

}  // namespace s3d

#include "atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>

namespace s3d {

AtomicFileWriter::AtomicFileWriter(std::filesystem::path path) : path_(std::move(path)) {
  // Hidden sibling in the same folder, so the rename stays on one file system.
  std::string name = path_.filename().string();
  name.insert(0, 1, '.');
  name += ".tmp";
  name += std::to_string(::getpid());
  tmp_ = path_.parent_path() / name;
  file_ = std::fopen(tmp_.c_str(), "wb");
  if (!file_) throw std::runtime_error(path_.string() + ": cannot write: " + std::strerror(errno));
}

AtomicFileWriter::~AtomicFileWriter() {
  if (!file_) return;
  std::fclose(file_);
  std::remove(tmp_.c_str());
}

void AtomicFileWriter::fail(const char* what, int err) {
  if (file_) std::fclose(file_);
  file_ = nullptr;
  std::remove(tmp_.c_str());
  throw std::runtime_error(path_.string() + ": " + what + ": " + std::strerror(err));
}

void AtomicFileWriter::write(std::string_view piece) {
  if (std::fwrite(piece.data(), 1, piece.size(), file_) != piece.size()) fail("cannot write", errno);
  // Long files: the disk starts on what is written while the rest is made, so the fsync at the
  // commit has less left to wait for. Only a hint: its failure changes nothing.
  unsynced_ += piece.size();
  if (unsynced_ >= kWritebackBytes && std::fflush(file_) == 0) {
    ::sync_file_range(::fileno(file_), 0, 0, SYNC_FILE_RANGE_WRITE);
    unsynced_ = 0;
  }
}

void AtomicFileWriter::commit() {
  if (std::fflush(file_) != 0 || ::fsync(::fileno(file_)) != 0) fail("cannot write", errno);
  std::FILE* f = std::exchange(file_, nullptr);
  if (std::fclose(f) != 0) {
    const int err = errno;
    std::remove(tmp_.c_str());
    throw std::runtime_error(path_.string() + ": cannot write: " + std::strerror(err));
  }
  std::error_code ec;
  std::filesystem::rename(tmp_, path_, ec);
  if (ec) {
    std::remove(tmp_.c_str());
    throw std::runtime_error(path_.string() + ": cannot replace: " + ec.message());
  }
}

void write_file_atomically(const std::filesystem::path& path, std::string_view content) {
  AtomicFileWriter file(path);
  file.write(content);
  file.commit();
}

void write_file_atomically(const std::filesystem::path& path, std::span<const std::string> pieces) {
  AtomicFileWriter file(path);
  for (const std::string& piece : pieces) file.write(piece);
  file.commit();
}

}  // namespace s3d

// Files are written to a temporary name beside the target and renamed over it only when complete,
// so an interrupted or failed write never leaves a half-written file or destroys an older one.
#pragma once

#include <cstdio>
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

// The same, streamed: write() the pieces as they are made, then commit() (flush, fsync, rename).
// A writer destroyed before commit() removes its temporary file and leaves `path` as it was.
class AtomicFileWriter {
 public:
  explicit AtomicFileWriter(std::filesystem::path path);
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;
  ~AtomicFileWriter();

  void write(std::string_view piece);
  void commit();

 private:
  [[noreturn]] void fail(const char* what, int err);
  std::filesystem::path path_, tmp_;
  std::FILE* file_ = nullptr;
  static constexpr std::size_t kWritebackBytes = std::size_t{4} << 20;
  std::size_t unsynced_ = 0;
};

}  // namespace s3d

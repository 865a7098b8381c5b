// Runs the settle3d binary for the command-line tests and captures exit code, stdout and stderr.
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace s3d::test {

struct CommandResult {
  int exit_code = -1;
  std::string out, err;
};

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

// A fresh scratch folder per test (removed when it goes out of scope).
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& name)
      : path_(std::filesystem::temp_directory_path() / ("settle3d_test_" + name + "_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() { std::filesystem::remove_all(path_); }
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// Runs `settle3d <args>` (args already shell-quoted by the caller where needed), in the current
// folder or, with `in_scratch`, inside the scratch folder (relative paths are then its own).
inline CommandResult run_settle3d(const std::string& args, const std::filesystem::path& scratch,
                                  bool in_scratch = false) {
  const auto out = scratch / "cmd.out", err = scratch / "cmd.err";
  const std::string cd = in_scratch ? "cd '" + scratch.string() + "' && " : "";
  const std::string cmd = cd + std::string(SETTLE3D_BINARY) + " " + args + " > '" + out.string() +
                          "' 2> '" + err.string() + "'";
  const int status = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_text(out);
  r.err = read_text(err);
  return r;
}

// Runs `settle3d <args>` inside the scratch folder on a pseudo-terminal (script(1) from
// util-linux): what a user at a terminal sees, stdout and stderr together, in `out`.
inline CommandResult run_settle3d_on_terminal(const std::string& args, const std::filesystem::path& scratch) {
  const auto out = scratch / "tty.out";
  const std::string inner = "cd '" + scratch.string() + "' && " + std::string(SETTLE3D_BINARY) + " " + args;
  const std::string cmd = "script -qec \"" + inner + "\" /dev/null > '" + out.string() + "' 2>&1 < /dev/null";
  const int status = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_text(out);
  return r;
}

}  // namespace s3d::test

// Errors in two tiers: programmer mistakes are asserts; bad user data (scene files, command-line
// values, pack files) is an InputError with a message that names the file, the line or key and
// what is wrong. The command-line tool turns an InputError into exit code 2.
#pragma once

#include <stdexcept>
#include <string>

namespace s3d {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace s3d

// Ctrl-C and SIGTERM during the long commands (run, properties): the first asks the work to stop
// (`stop`), the second skips what is still optional (`skip_optional`: run's viewer files), the
// third ends the program at once, removing unfinished temporaries.
#pragma once

#include <atomic>

namespace s3d::cli {

struct Interrupts {
  static std::atomic<bool> stop;
  static std::atomic<bool> skip_optional;
};

// Installs the handler for SIGINT and SIGTERM while it lives, the default again after.
class InterruptScope {
 public:
  InterruptScope();
  ~InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;
};

}  // namespace s3d::cli

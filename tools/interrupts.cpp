#include "interrupts.h"

#include <unistd.h>

#include <csignal>
#include <cstring>

#include "settle3d/errors.h"
#include "settle3d/output_folder.h"

namespace s3d::cli {

std::atomic<bool> Interrupts::stop{false};
std::atomic<bool> Interrupts::skip_optional{false};

namespace {

std::atomic<int> g_signals{0};

void say(const char* text) {  // async-signal-safe
  const ssize_t ignored = ::write(STDERR_FILENO, text, std::strlen(text));
  (void)ignored;
}

// The first stops settling after the grains in flight; the pack is then saved before anything
// else. The second skips the viewer files (pack.obj, pack.wrl) still to come. The third ends the
// program at once, without temporaries, saving nothing more.
extern "C" void on_signal(int) {
  const int n = g_signals.fetch_add(1) + 1;
  if (n == 1) {
    Interrupts::stop.store(true);
    say("\nsettle3d: stopping after the grains in flight; the pack is saved first "
        "(Ctrl-C again: skip the viewer files; a third time: quit, saving nothing more)\n");
  } else if (n == 2) {
    Interrupts::skip_optional.store(true);
    say("\nsettle3d: the viewer files will be skipped; the pack is saved\n");
  } else {
    s3d::remove_unfinished_temporaries();
    say("\nsettle3d: quit\n");
    ::_exit(130);
  }
}

}  // namespace

InterruptScope::InterruptScope() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

InterruptScope::~InterruptScope() {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}

}  // namespace s3d::cli

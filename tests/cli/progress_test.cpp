// The progress line of `run` on a terminal (a pseudo-terminal from script(1), util-linux, which
// every Debian system has): the layer, how full the box is and, once the deposit has risen, the
// time left.
#include <gtest/gtest.h>

#include <string>

#include "tests/cli/cli_runner.h"

namespace s3d::test {
namespace {

TEST(Progress, RunOnATerminalSaysTheLayerTheFillAndTheTimeLeft) {
  ScratchDir dir("progress_run");
  write_text(dir / "scene.toml", R"([box]
size = [2.0, 2.0, 2.0]
[run]
seed = 2
processes = ["translation", "rotation"]
[[layer]]
top = 1.0
[[layer.grain]]
type = "quartz"
fractions = [{ min = 0.063, max = 0.12, mass_percent = 100.0 }]
[[layer]]
[[layer.grain]]
type = "feldspar"
fractions = [{ min = 0.063, max = 0.12, mass_percent = 100.0 }]
)");
  const CommandResult r = run_settle3d_on_terminal("run scene.toml -o out --threads 1", dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("layer 1 of 2 | "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("layer 2 of 2 | "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" % filled ("), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" s left"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace s3d::test

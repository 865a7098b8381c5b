// A real SIGINT: the run writes a complete pack.s3d of what has settled and exits 130;
// `run SCENE --resume OUTDIR` finishes it, byte-identical to an uninterrupted run. Bad resumes
// are refused with exit 2.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "tests/cli/cli_runner.h"

namespace s3d::test {
namespace {

TEST(Resume, InterruptedBySigintThenResumedGivesTheSamePack) {
  ScratchDir dir("resume_sigint");
  const std::string scene = std::string(SETTLE3D_SCENES) + "/quartz_fine_medium_tr.toml";
  const auto part = dir / "part";
  // Started directly (fork/exec) so that the signal reaches settle3d itself.
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string out = part.string();
    ::execl(SETTLE3D_BINARY, SETTLE3D_BINARY, "run", scene.c_str(), "-o", out.c_str(), "--quiet", "--seed", "4",
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  ::kill(pid, SIGINT);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 130) << "the run finished before the signal; make it longer";
  const std::string report = read_text(part / "report.json");
  EXPECT_NE(report.find("\"stop_reason\": \"interrupted\""), std::string::npos) << report;

  const CommandResult resumed = run_settle3d("run '" + scene + "' --resume '" + part.string() + "' --quiet", dir.path());
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  const CommandResult full =
      run_settle3d("run '" + scene + "' -o '" + (dir / "full").string() + "' --quiet --seed 4", dir.path());
  ASSERT_EQ(full.exit_code, 0) << full.err;
  EXPECT_TRUE(read_text(part / "pack.obj") == read_text(dir / "full" / "pack.obj"));

  // A finished run has nothing to resume; another scene file is refused.
  const CommandResult again = run_settle3d("run '" + scene + "' --resume '" + part.string() + "'", dir.path());
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_NE(again.err.find("complete"), std::string::npos) << again.err;
  const std::string other = std::string(SETTLE3D_SCENES) + "/quartz_medium_tr.toml";
  const CommandResult wrong = run_settle3d("run '" + other + "' --resume '" + part.string() + "'", dir.path());
  EXPECT_EQ(wrong.exit_code, 2);
  EXPECT_NE(wrong.err.find("another scene"), std::string::npos) << wrong.err;
}

TEST(Resume, DamagedPackFileIsRefused) {
  ScratchDir dir("resume_damaged");
  const std::string scene = std::string(SETTLE3D_SCENES) + "/quartz_medium_t.toml";
  std::filesystem::create_directories(dir / "out");
  write_text(dir / "out" / "pack.s3d", "SETTLE3D but not really a pack");
  const CommandResult r = run_settle3d("run '" + scene + "' --resume '" + (dir / "out").string() + "'", dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("pack.s3d"), std::string::npos) << r.err;
  const CommandResult none = run_settle3d("run '" + scene + "' --resume '" + (dir / "nowhere").string() + "'", dir.path());
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.err.find("no such file"), std::string::npos) << none.err;
}

}  // namespace
}  // namespace s3d::test

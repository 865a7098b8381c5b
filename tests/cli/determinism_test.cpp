// Same scene and seed give the same pack, byte for byte, whatever the thread count; and the same
// report figures (timings and the thread count aside).
#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include "tests/cli/cli_runner.h"

namespace s3d::test {
namespace {

// report.json without the lines that may differ between runs of the same pack.
std::string report_figures(const std::string& json) {
  std::istringstream in(json);
  std::string line, out;
  while (std::getline(in, line)) {
    if (line.find("\"elapsed_s\"") != std::string::npos ||
        line.find("\"grains_per_s\"") != std::string::npos ||
        line.find("\"threads\"") != std::string::npos ||
        // Work counters: parallel runs settle some grains twice (speculation), same pack.
        line.find("_pairs\"") != std::string::npos || line.find("\"sweeps\"") != std::string::npos ||
        line.find("\"resettled\"") != std::string::npos)
      continue;
    out += line + "\n";
  }
  return out;
}

void expect_same_pack_with_1_and_2_threads(const std::string& scene_name, const std::string& extra,
                                           const std::string& scene_text = "") {
  ScratchDir dir("determinism_" + scene_name);
  std::string scene = std::string(SETTLE3D_SCENES) + "/" + scene_name;
  if (!scene_text.empty()) {
    scene = (dir / scene_name).string();
    write_text(scene, scene_text);
  }
  std::string files[2][3];
  for (int threads = 1; threads <= 2; ++threads) {
    const auto out = dir / (std::string("t") + std::to_string(threads));
    const CommandResult r = run_settle3d("run '" + scene + "' -o '" + out.string() + "' --quiet --threads " +
                                             std::to_string(threads) + " " + extra,
                                         dir.path());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    files[threads - 1][0] = read_text(out / "pack.obj");
    files[threads - 1][1] = report_figures(read_text(out / "report.json"));
    files[threads - 1][2] = read_text(out / "pack.poly");
  }
  ASSERT_GT(files[0][0].size(), 1000u);
  EXPECT_TRUE(files[0][0] == files[1][0]) << "pack.obj differs between 1 and 2 threads";
  EXPECT_EQ(files[0][1], files[1][1]);
  EXPECT_TRUE(files[0][2] == files[1][2]) << "pack.poly differs between 1 and 2 threads";
}

TEST(Determinism, TranslationPackIdenticalWithOneAndTwoThreads) {
  expect_same_pack_with_1_and_2_threads("quartz_fine_medium_t.toml", "--seed 3");
}

TEST(Determinism, RotationSlidingPackIdenticalWithOneAndTwoThreads) {
  expect_same_pack_with_1_and_2_threads("quartz_feldspar_mica_medium_trs.toml", "--seed 4");
}

TEST(Determinism, PeriodicRotationPackIdenticalWithOneAndTwoThreads) {
  const std::string text = read_text(std::string(SETTLE3D_SCENES) + "/quartz_medium_tr.toml") +
                           "\n[boundaries]\nsides = \"periodic\"\n";
  expect_same_pack_with_1_and_2_threads("periodic_tr.toml", "--seed 5", text);
}

}  // namespace
}  // namespace s3d::test

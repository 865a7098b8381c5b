// Same scene and seed give the same pack, byte for byte, whatever the thread count and the kernel
// variant; and the same report figures (timings, the thread count and work counters aside).
#include <gtest/gtest.h>

#include <array>
#include <sstream>
#include <string>
#include <vector>

#include "kernels/simd_isa.h"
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
        line.find("\"contact_searches\"") != std::string::npos ||
        line.find("\"sweep_second_tries\"") != std::string::npos ||
        line.find("\"resettled\"") != std::string::npos)
      continue;
    out += line + "\n";
  }
  return out;
}

// Runs the scene with each set of options and expects the same pack.obj, pack.wrl, pack.ply and
// report figures from all of them.
void expect_same_pack(const std::string& scene_name, const std::string& extra,
                      const std::vector<std::string>& variants, const std::string& scene_text = "") {
  ScratchDir dir("determinism_" + scene_name);
  std::string scene = std::string(SETTLE3D_SCENES) + "/" + scene_name;
  if (!scene_text.empty()) {
    scene = (dir / scene_name).string();
    write_text(scene, scene_text);
  }
  std::vector<std::array<std::string, 4>> files;
  for (std::size_t v = 0; v < variants.size(); ++v) {
    std::string name = "variant_";  // (not "v" + to_string: GCC 12 warns about it falsely)
    name += std::to_string(v);
    const auto out = dir / name;
    const CommandResult r =
        run_settle3d("run '" + scene + "' -o '" + out.string() + "' --quiet --outputs obj,wrl,ply " + variants[v] + " " + extra, dir.path());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    files.push_back({read_text(out / "pack.obj"), report_figures(read_text(out / "report.json")),
                     read_text(out / "pack.wrl"), read_text(out / "pack.ply")});
  }
  ASSERT_GT(files[0][0].size(), 1000u);
  for (std::size_t v = 1; v < variants.size(); ++v) {
    EXPECT_TRUE(files[0][0] == files[v][0]) << "pack.obj differs between '" << variants[0] << "' and '" << variants[v] << "'";
    EXPECT_EQ(files[0][1], files[v][1]) << variants[v];
    EXPECT_TRUE(files[0][2] == files[v][2]) << "pack.wrl differs between '" << variants[0] << "' and '" << variants[v] << "'";
    EXPECT_TRUE(files[0][3] == files[v][3]) << "pack.ply differs between '" << variants[0] << "' and '" << variants[v] << "'";
  }
}

// One and two worker threads, and the scalar reference kernels beside the batched ones.
const std::vector<std::string> kVariants = {"--threads 1", "--threads 2", "--threads 2 --kernels reference"};

void expect_same_pack_with_1_and_2_threads(const std::string& scene_name, const std::string& extra,
                                           const std::string& scene_text = "") {
  expect_same_pack(scene_name, extra, kVariants, scene_text);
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

// One golden hash per scene (pack_hash in report.json: the grains' records and vertices), the
// same for 1, 2, 3 and 7 threads, every kernel variant and with the Embree ray bound on (it only
// prunes). The hashes are those of the packs that commit 1086245 built (before the batched rotation path and the barrier-free scheduler), so
// they also prove that the speed work changed no pack. A change to the physics changes them on
// purpose; then they are updated with the reason in the commit. (They hold for Debian 12's libm:
// another libm may round atan2 or acos differently.)
struct Golden {
  const char* scene;
  const char* extra;
  const char* hash;
  const char* text_suffix;  // appended to the scene file, or null
};

std::string report_hash(const std::string& json) {
  const std::string key = "\"pack_hash\": \"";
  const std::size_t at = json.find(key);
  return at == std::string::npos ? "" : json.substr(at + key.size(), 16);
}

TEST(Determinism, GoldenPackHashAcrossThreadsAndKernelVariants) {
  const Golden cases[] = {
      {"quartz_fine_medium_t.toml", "--seed 3", "207510c2b1f3dd23", nullptr},
      {"quartz_medium_tr.toml", "--seed 2", "a563be477ae9428c", nullptr},
      {"quartz_medium_trs.toml", "--seed 5", "2cee9ae94780578a", "\n[boundaries]\nsides = \"periodic\"\n"},
  };
  std::vector<std::string> variants = {"--threads 1", "--threads 2", "--threads 3", "--threads 7",
                                       "--threads 2 --kernels reference", "--threads 3 --kernels batched-sse2",
                                       "--threads 2 --ray-bound"};
  if (s3d::kern::cpu_has_avx2()) variants.push_back("--threads 2 --kernels batched-avx2");
  if (s3d::kern::cpu_has_avx512()) variants.push_back("--threads 1 --kernels batched-avx512");
  for (const Golden& g : cases) {
    ScratchDir dir(std::string("golden_") + g.scene);
    std::string scene = std::string(SETTLE3D_SCENES) + "/" + g.scene;
    if (g.text_suffix) {
      scene = (dir / "scene.toml").string();
      write_text(scene, read_text(std::string(SETTLE3D_SCENES) + "/" + g.scene) + g.text_suffix);
    }
    for (std::size_t v = 0; v < variants.size(); ++v) {
      std::string name = "variant_";
      name += std::to_string(v);
      const auto out = dir / name;
      const CommandResult r = run_settle3d(
          "run '" + scene + "' -o '" + out.string() + "' --quiet " + variants[v] + " " + g.extra, dir.path());
      ASSERT_EQ(r.exit_code, 0) << r.err;
      EXPECT_EQ(report_hash(read_text(out / "report.json")), g.hash) << g.scene << " " << g.extra << " " << variants[v];
    }
  }
}

}  // namespace
}  // namespace s3d::test

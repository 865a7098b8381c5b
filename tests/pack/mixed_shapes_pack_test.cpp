// Grains of different topologies in one pack (issue 10): a level-3 quartz beside a level-1 mica
// (and, with shapes from files, grains whose meshes are their own). The pack is judged by the
// independent checker, then taken through pack.s3d, the analysis and the exports, each of which
// must see every grain with its own vertex and triangle counts.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include <cstring>
#include <sstream>
#include <unistd.h>

#include "settle3d/analysis.h"
#include "settle3d/errors.h"
#include "settle3d/exports.h"
#include "settle3d/pack_file.h"
#include "settle3d/scene.h"
#include "settle3d/simulation.h"
#include "tests/pack/pack_checks.h"

namespace s3d::test {
namespace {

namespace fs = std::filesystem;

constexpr const char* kMixedRefinement = R"(
[box]
size = [1.6, 1.6, 1.6]
[run]
seed = 5
refinement = 2
processes = ["translation", "rotation"]
[boundaries]
sides = "periodic"
[[grain]]
type = "quartz"
refinement = 3
mass_percent = { medium_sand = 70.0 }
[[grain]]
type = "mica"
refinement = 1
fractions = [{ min = 0.3, max = 0.5, mass_percent = 30.0 }]
)";

fs::path temp_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("settle3d_mixed_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

const Pack& mixed_pack() {
  static const Pack pack = run_scene(parse_scene(kMixedRefinement, "mixed.toml"));
  return pack;
}

// Every grain's vertex count from its kind's level (10 4^n + 2), independent of the pack's tables.
std::uint32_t expected_vertices(const Pack& pack, std::size_t g) {
  const int level = pack.scene.grains[pack.grains[g].kind].type == "quartz" ? 3 : 1;
  return 10u * (1u << (2 * level)) + 2u;
}

TEST(MixedTopologies, PerTypeRefinementSettlesToACheckedPack) {
  const Pack& pack = mixed_pack();
  ASSERT_GE(pack.grains.size(), 40u);
  EXPECT_EQ(pack.shapes.size(), 2u);
  std::set<std::uint32_t> kinds;
  std::uint64_t vertices = 0;
  for (std::size_t g = 0; g < pack.grains.size(); ++g) {
    kinds.insert(pack.grains[g].kind);
    EXPECT_EQ(pack.vertex_count(g), expected_vertices(pack, g)) << "grain " << g;
    EXPECT_EQ(pack.triangles_of(g).size(), 2u * (expected_vertices(pack, g) - 2)) << "grain " << g;
    vertices += expected_vertices(pack, g);
  }
  EXPECT_EQ(kinds.size(), 2u) << "both types settled";
  EXPECT_EQ(pack.vertices.size(), 3 * vertices);
  EXPECT_EQ(pack.stats.forced_stops, 0u);
  expect_no_interpenetration(pack);
  expect_every_grain_stable(pack);
}

TEST(MixedTopologies, SameHashWithTwoThreads) {
  RunOptions two;
  two.threads = 2;
  const Pack b = run_scene(parse_scene(kMixedRefinement, "mixed.toml"), two);
  EXPECT_EQ(pack_hash(b), pack_hash(mixed_pack()));
}

TEST(MixedTopologies, PackFileRoundTripAndOlderFormatsRefused) {
  const Pack& pack = mixed_pack();
  const fs::path dir = temp_dir("file");
  write_pack_file(pack, dir / "pack.s3d");
  const Pack back = read_pack_file(dir / "pack.s3d");
  EXPECT_EQ(pack_hash(back), pack_hash(pack));
  EXPECT_EQ(back.shapes, pack.shapes);
  ASSERT_EQ(back.grains.size(), pack.grains.size());
  for (std::size_t g = 0; g < pack.grains.size(); ++g) {
    EXPECT_EQ(back.grains[g].shape, pack.grains[g].shape);
    EXPECT_EQ(back.grains[g].first_vertex, pack.grains[g].first_vertex);
  }
  EXPECT_EQ(back.vertices, pack.vertices);
  // Format 2 holds one topology: writing this pack in it is refused, not truncated.
  try {
    write_pack_file(pack, dir / "old.s3d", 2);
    ADD_FAILURE() << "format 2 accepted two topologies";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("needs format 3"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "old.s3d"));
  fs::remove_all(dir);
}

TEST(MixedTopologies, AnalysisAndExportsSeeEveryGrainWhole) {
  const Pack& pack = mixed_pack();
  const PackAnalysis a = analyze(pack);
  // Periodic sides: a grain wholly between floor and top lies in the box with all its volume (at
  // its images), one wholly above it with none; each measured with its own mesh.
  ASSERT_EQ(a.grain_volume_in_box.size(), pack.grains.size());
  const double top = pack.scene.box_origin[1] + pack.scene.box_size[1];
  std::size_t inside = 0, above = 0;
  for (std::size_t g = 0; g < pack.grains.size(); ++g) {
    double lo = 1e300, hi = -1e300;
    for (std::uint32_t i = 0; i < pack.vertex_count(g); ++i) lo = std::min(lo, pack.vertex(g, i)[1]), hi = std::max(hi, pack.vertex(g, i)[1]);
    if (hi < top) {
      ++inside;
      EXPECT_NEAR(a.grain_volume_in_box[g], pack.grains[g].volume, 1e-12 * pack.grains[g].volume) << "grain " << g;
    } else if (lo > top) {
      ++above;
      EXPECT_EQ(a.grain_volume_in_box[g], 0.0) << "grain " << g;
    }
  }
  EXPECT_GE(inside, 20u);  // the box is full: the last 50 grains or so lie above its top
  EXPECT_GE(above, 1u);

  const fs::path dir = temp_dir("exports");
  // OBJ: one `o` per grain with its own vertex and face counts.
  write_obj(pack, dir / "pack.obj");
  std::ifstream obj(dir / "pack.obj");
  std::vector<std::pair<std::size_t, std::size_t>> counts;  // (vertices, faces) per object
  std::size_t max_index = 0, total_v = 0;
  for (std::string line; std::getline(obj, line);) {
    if (line.rfind("o ", 0) == 0) counts.emplace_back(0, 0);
    if (line.rfind("v ", 0) == 0) ++counts.back().first, ++total_v;
    if (line.rfind("f ", 0) == 0) {
      ++counts.back().second;
      std::istringstream f(line.substr(2));
      for (std::size_t i; f >> i;) {
        max_index = std::max(max_index, i);
        EXPECT_LE(i, total_v) << "face refers to a later grain's vertex";
        EXPECT_GT(i, total_v - counts.back().first) << "face refers to an earlier grain's vertex";
      }
    }
  }
  ASSERT_EQ(counts.size(), pack.grains.size());
  for (std::size_t g = 0; g < pack.grains.size(); ++g) {
    EXPECT_EQ(counts[g].first, expected_vertices(pack, g));
    EXPECT_EQ(counts[g].second, 2 * (expected_vertices(pack, g) - 2));
  }
  EXPECT_EQ(max_index, pack.vertices.size() / 3);
  // Binary STL: the header count is the sum of the grains' triangles.
  write_stl(pack, dir / "pack.stl");
  std::ifstream stl(dir / "pack.stl", std::ios::binary);
  char header[84];
  stl.read(header, 84);
  std::uint32_t facets = 0;
  std::memcpy(&facets, header + 80, 4);
  EXPECT_EQ(facets, pack.triangle_count());
  EXPECT_EQ(fs::file_size(dir / "pack.stl"), 84 + 50 * std::uintmax_t{facets});
  // VTP and PLC write without complaint and hold every point.
  write_vtp(pack, dir / "pack.vtp");
  write_poly(pack, dir / "pack.poly");
  std::ifstream poly(dir / "pack.poly");
  std::string line;
  while (std::getline(poly, line) && line[0] == '#') {
  }
  EXPECT_EQ(std::stoull(line), pack.vertices.size() / 3);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace s3d::test

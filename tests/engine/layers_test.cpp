// Layered scenes and deposits onto saved packs (docs/scenes.md, "Layers"): a layer is the scene it
// would be alone, filled to its top; the next layer's grains all come after it; `--on` and
// resume give the same pack every time, whatever the thread count.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <filesystem>
#include <vector>

#include "settle3d/analysis.h"
#include "settle3d/errors.h"
#include "settle3d/pack_file.h"
#include "settle3d/simulation.h"

namespace s3d {
namespace {

namespace fs = std::filesystem;

// Coarse grains to `top`, then finer ones to the box top.
std::string two_layers(const char* processes, double height = 1.6) {
  return std::string(R"([box]
size = [3.0, )") + std::to_string(height) + R"(, 3.0]
[run]
seed = 7
processes = )" + processes + R"(
[[layer]]
top = 0.8
[[layer.grain]]
type = "quartz"
fractions = [{ min = 0.3, max = 0.45, mass_percent = 100.0 }]
[[layer]]
[[layer.grain]]
type = "quartz"
fractions = [{ min = 0.15, max = 0.25, mass_percent = 60.0 }]
[[layer.grain]]
type = "feldspar"
fractions = [{ min = 0.15, max = 0.25, mass_percent = 40.0 }]
)";
}

// Layer 1 of two_layers() as a scene of its own: the box ends at the layer's top.
std::string first_layer_alone(const char* processes) {
  return std::string(R"([box]
size = [3.0, 0.8, 3.0]
[run]
seed = 7
processes = )") + processes + R"(
[[grain]]
type = "quartz"
fractions = [{ min = 0.3, max = 0.45, mass_percent = 100.0 }]
)";
}

const char* kT = R"(["translation"])";
const char* kTR = R"(["translation", "rotation"])";

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / ("settle3d_layers_" + std::to_string(::getpid()) + "_" + name);
}

Pack run(const std::string& text, int threads = 1, const Pack* on = nullptr) {
  RunOptions o;
  o.threads = threads;
  o.on = on;
  return run_scene(parse_scene(text, "scene.toml"), o);
}

// Grains [first, first + n) of a and grains [0, n) of b: identical records and vertex bits.
void expect_same_grains(const Pack& a, std::size_t first, const Pack& b, std::size_t n) {
  ASSERT_EQ(a.shapes, b.shapes);
  ASSERT_LE(first + n, a.grains.size());
  ASSERT_LE(n, b.grains.size());
  if (n == 0) return;
  const std::size_t values = 3 * (b.grains[n - 1].first_vertex + b.vertex_count(n - 1));
  EXPECT_EQ(std::memcmp(a.vertex_data(first), b.vertices.data(), values * sizeof(double)), 0);
  for (std::size_t g = 0; g < n; ++g) {
    EXPECT_EQ(a.grains[first + g].stream_index, b.grains[g].stream_index);
    EXPECT_EQ(a.grains[first + g].cg, b.grains[g].cg);
    EXPECT_EQ(a.grains[first + g].sieve_diameter, b.grains[g].sieve_diameter);
  }
}

std::size_t count_layer(const Pack& p, std::uint32_t layer) {
  std::size_t n = 0;
  for (const PackGrain& g : p.grains) n += g.layer == layer;
  return n;
}

class LayerTest : public ::testing::TestWithParam<const char*> {};

// Layer 1 is the same grains alone in a box that ends at its top, up to the grain where the
// deposit's surface reached that top: the alone pack's first grains, bit for bit (the alone
// scene has one layer and goes on until its box is full).
TEST_P(LayerTest, FirstLayerIsTheSceneAloneUpToItsTop) {
  const Pack layered = run(two_layers(GetParam()));
  const Pack alone = run(first_layer_alone(GetParam()));
  ASSERT_EQ(alone.stats.stop_reason, StopReason::full);
  ASSERT_EQ(layered.stats.stop_reason, StopReason::full);
  const std::size_t n1 = count_layer(layered, 0);
  ASSERT_GT(n1, 0u);
  ASSERT_LE(n1, alone.grains.size());
  expect_same_grains(layered, 0, alone, n1);
  // Layer 2 was deposited (more grains than the ones the full rule needs) and lies above
  // layer 1's top.
  std::vector<double> heights;
  for (const PackGrain& g : layered.grains)
    if (g.layer == 1) heights.push_back(g.cg[1]);
  EXPECT_GT(heights.size(), std::size_t{2 * layered.scene.full_after});
  std::nth_element(heights.begin(), heights.begin() + heights.size() / 2, heights.end());
  EXPECT_GT(heights[heights.size() / 2], 0.8);
}

TEST_P(LayerTest, EveryGrainOfLayerTwoWasDroppedAfterTheLastOfLayerOne) {
  const Pack p = run(two_layers(GetParam()));
  std::uint64_t last_of_one = 0, first_of_two = ~0ULL;
  for (std::size_t g = 0; g < p.grains.size(); ++g) {
    const PackGrain& pg = p.grains[g];
    if (pg.layer == 0) {
      last_of_one = std::max(last_of_one, pg.stream_index);
    } else {
      first_of_two = std::min(first_of_two, pg.stream_index);
    }
    if (g > 0) {
      EXPECT_GE(pg.layer, p.grains[g - 1].layer) << "grain " << g;
    }
    if (pg.layer == 0) {
      EXPECT_EQ(p.scene.grains[pg.kind].type, "quartz");  // feldspar is only in layer 2
    }
  }
  EXPECT_LT(last_of_one, first_of_two);
  EXPECT_EQ(p.stats.layer, 1u);
}

TEST_P(LayerTest, SamePackWhateverTheThreadCount) {
  const Pack one = run(two_layers(GetParam()), 1);
  for (int threads : {2, 3}) EXPECT_EQ(pack_hash(run(two_layers(GetParam()), threads)), pack_hash(one)) << threads;
}

// Interrupted once in each layer, saved, read back, resumed: the uninterrupted pack.
TEST_P(LayerTest, InterruptAndResumeGiveTheSamePack) {
  const Scene scene = parse_scene(two_layers(GetParam()), "scene.toml");
  const Pack full = run(two_layers(GetParam()), 2);
  const std::size_t n1 = count_layer(full, 0);
  for (std::size_t stop_after : {n1 / 2, n1 + 40}) {
    std::atomic<bool> stop{false};
    RunOptions first;
    first.threads = 2;
    first.stop = &stop;
    first.progress_interval_s = 0.0;
    first.progress = [&](const Progress& p) {
      if (p.settled >= stop_after) stop.store(true);
    };
    const Pack part = run_scene(scene, first);
    ASSERT_EQ(part.stats.stop_reason, StopReason::interrupted);
    const fs::path path = temp_file("part.s3d");
    write_pack_file(part, path);
    const Pack saved = read_pack_file(path);
    fs::remove(path);
    EXPECT_EQ(saved.stats.layer, part.stats.layer);
    RunOptions second;
    second.threads = 1;
    second.resume = &saved;
    const Pack resumed = run_scene(scene, second);
    EXPECT_EQ(pack_hash(resumed), pack_hash(full)) << "stopped after " << stop_after;
    EXPECT_EQ(resumed.stats.grains_generated, full.stats.grains_generated);
  }
}

// Per-layer figures add up to the pack's: grains, pore volume over the slabs, mass spectra.
TEST(LayerAnalysis, LayersAddUpToThePack) {
  const Pack p = run(two_layers(kTR));
  const PackAnalysis a = analyze(p);
  ASSERT_EQ(a.layers.size(), 2u);
  EXPECT_EQ(a.layers[0].grains_in_box + a.layers[1].grains_in_box, a.grains_in_box);
  EXPECT_DOUBLE_EQ(a.layers[0].top_mm, 0.8);
  EXPECT_DOUBLE_EQ(a.layers[1].bottom_mm, 0.8);
  EXPECT_DOUBLE_EQ(a.layers[1].top_mm, 1.6);
  double pore = 0.0;
  for (const LayerAnalysis& la : a.layers) {
    pore += la.porosity * (la.top_mm - la.bottom_mm) * 3.0 * 3.0;
    double percent = 0.0;
    for (const ClassShare& c : la.mass_percent) percent += c.settled_percent;
    EXPECT_NEAR(percent, 100.0, 1e-9);
  }
  EXPECT_NEAR(pore / a.bulk_volume_mm3, a.porosity_total, 1e-9);
  // The coarse layer sorts its own sizes only: P25 and P75 inside 0.3-0.45 mm.
  EXPECT_GE(a.layers[0].sorting.p25_mm, 0.3);
  EXPECT_LE(a.layers[0].sorting.p75_mm, 0.45);
  EXPECT_LE(a.layers[1].sorting.p75_mm, 0.25);
  const PorosityProfile y = porosity_profile(p, Axis::y, 16);
  ASSERT_EQ(y.layer_tops_mm.size(), 1u);
  EXPECT_DOUBLE_EQ(y.layer_tops_mm[0], 0.8);
  EXPECT_TRUE(porosity_profile(p, Axis::x, 4).layer_tops_mm.empty());
}

INSTANTIATE_TEST_SUITE_P(Processes, LayerTest, ::testing::Values(kT, kTR),
                         [](const auto& param_info) { return std::string(param_info.param == kT ? "t" : "tr"); });

// --on: the base pack's grains stay as they are, the new ones come after them in a taller box,
// and the same base and scene give the same pack (also through a save and a resume).
TEST(DepositOn, KeepsTheBaseAndIsDeterministic) {
  const Pack base = run(first_layer_alone(kTR));
  const fs::path base_file = temp_file("base.s3d");
  write_pack_file(base, base_file);
  const Pack saved_base = read_pack_file(base_file);
  fs::remove(base_file);

  const std::string upper = std::string(R"([box]
size = [3.0, 1.6, 3.0]
[run]
seed = 11
processes = ["translation", "rotation"]
[[grain]]
type = "feldspar"
fractions = [{ min = 0.15, max = 0.25, mass_percent = 100.0 }]
)");
  const Pack a = run(upper, 1, &saved_base);
  const Pack b = run(upper, 2, &saved_base);
  EXPECT_EQ(pack_hash(a), pack_hash(b));
  ASSERT_GT(a.grains.size(), base.grains.size());
  expect_same_grains(a, 0, base, base.grains.size());
  ASSERT_EQ(a.scene.layers.size(), 2u);
  EXPECT_EQ(a.scene.first_own_layer, 1u);
  for (std::size_t g = base.grains.size(); g < a.grains.size(); ++g) {
    EXPECT_EQ(a.grains[g].layer, 1u);
    EXPECT_GE(a.grains[g].stream_index, base.stats.grains_generated);
    EXPECT_EQ(a.scene.grains[a.grains[g].kind].type, "feldspar");
  }

  // Saved and read back: the foundation is part of the pack.
  const fs::path file = temp_file("on.s3d");
  write_pack_file(a, file);
  const Pack back = read_pack_file(file);
  EXPECT_EQ(pack_hash(back), pack_hash(a));
  ASSERT_EQ(back.scene.foundation.size(), 1u);
  EXPECT_EQ(back.scene.foundation[0].text, first_layer_alone(kTR));
  EXPECT_EQ(back.grains.back().layer, 1u);

  // Interrupted and resumed from the file: the same pack.
  std::atomic<bool> stop{false};
  RunOptions first;
  first.threads = 2;
  first.on = &saved_base;
  first.stop = &stop;
  first.progress_interval_s = 0.0;
  first.progress = [&](const Progress& p) {
    if (p.settled >= base.grains.size() + 30) stop.store(true);
  };
  const Scene scene = parse_scene(upper, "scene.toml");
  const Pack part = run_scene(scene, first);
  ASSERT_EQ(part.stats.stop_reason, StopReason::interrupted);
  write_pack_file(part, file);
  const Pack saved = read_pack_file(file);
  fs::remove(file);
  RunOptions second;
  second.resume = &saved;
  EXPECT_EQ(pack_hash(run_scene(scene, second)), pack_hash(a));
}

// The deposit's time is its own: a base pack that took (say) a day adds nothing to it.
TEST(DepositOn, ItsTimeIsItsOwn) {
  Pack base = run(first_layer_alone(kT));
  base.stats.elapsed_s = 86400.0;
  const std::string upper = R"([box]
size = [3.0, 1.6, 3.0]
[run]
seed = 11
[[grain]]
type = "feldspar"
fractions = [{ min = 0.15, max = 0.25, mass_percent = 100.0 }]
)";
  const Pack a = run(upper, 1, &base);
  EXPECT_GT(a.stats.elapsed_s, 0.0);
  EXPECT_LT(a.stats.elapsed_s, 3600.0);
}

TEST(DepositOn, AnotherBoxIsRefusedNamingThePack) {
  const Pack base = run(first_layer_alone(kT));
  RunOptions o;
  o.on = &base;
  o.on_name = "base/pack.s3d";
  std::string wider = first_layer_alone(kT);
  wider.replace(wider.find("[3.0, 0.8, 3.0]"), 15, "[3.5, 1.6, 3.0]");
  try {
    run_scene(parse_scene(wider, "wider.toml"), o);
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("base/pack.s3d"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("x, z size"), std::string::npos) << e.what();
  }
}

// A pack of one layer written as format 1 (the old layout) reads back to the same pack.
TEST(PackFileVersion, VersionOneFilesStillRead) {
  const Pack p = run(first_layer_alone(kT));
  const fs::path v1 = temp_file("v1.s3d");
  write_pack_file(p, v1, 1);
  const Pack back = read_pack_file(v1);
  fs::remove(v1);
  EXPECT_EQ(pack_hash(back), pack_hash(p));
  EXPECT_EQ(back.stats.layer, 0u);
  EXPECT_EQ(back.scene.layers.size(), 1u);
  const Pack layered = run(two_layers(kT));
  EXPECT_THROW(write_pack_file(layered, v1, 1), InputError);
}

// Format 2 (one topology, before per-grain topologies) reads back to the same pack, layers and all.
TEST(PackFileVersion, VersionTwoFilesStillRead) {
  const Pack layered = run(two_layers(kT));
  ASSERT_EQ(layered.shapes.size(), 1u);
  const fs::path v2 = temp_file("v2.s3d"), v3 = temp_file("v3.s3d");
  write_pack_file(layered, v2, 2);
  write_pack_file(layered, v3);
  EXPECT_LT(fs::file_size(v2), fs::file_size(v3));  // no per-grain topology index
  const Pack back = read_pack_file(v2);
  fs::remove(v2);
  fs::remove(v3);
  EXPECT_EQ(pack_hash(back), pack_hash(layered));
  EXPECT_EQ(back.shapes, layered.shapes);
  EXPECT_EQ(back.scene.layers.size(), 2u);
}


// Where a layer ends (docs/scenes.md, "Layers"): layer 1's grains lie within one of its largest
// grains D of its top (each reaches below top + D, and 99 % of the centres lie below it), for coarse and fine grains, with stop sides and periodic ones, and layer 2
// lies on it. Before the surface rule, one grain dropping into a hole reset the count of
// "full_after in a row above the top" and 0.2-0.63 mm grains filled a 3 mm box nearly to its
// top (centres up to 2.87 mm over top = 1.5). Heights are measured here from the pack's own
// vertices and centres, and compared with what analyze() reports. (Translation alone builds a
// ballistic deposit, whose towers rise above any surface: docs/pathway.md.)
struct BoundaryCase {
  const char* name;
  double box, top, d_min, d_max;
  const char* sides;
  const char* processes;
};

std::string boundary_scene(const BoundaryCase& c) {
  char buf[1200];
  std::snprintf(buf, sizeof buf, R"([box]
size = [%g, %g, %g]
[run]
seed = 4
processes = %s
[boundaries]
sides = "%s"
[[layer]]
top = %g
[[layer.grain]]
type = "quartz"
fractions = [{ min = %g, max = %g, mass_percent = 100.0 }]
[[layer]]
[[layer.grain]]
type = "feldspar"
fractions = [{ min = %g, max = %g, mass_percent = 100.0 }]
)",
                c.box, c.box, c.box, c.processes, c.sides, c.top, c.d_min, c.d_max, c.d_min, c.d_max);
  return buf;
}

void PrintTo(const BoundaryCase& c, std::ostream* os) { *os << c.name; }

class LayerBoundary : public ::testing::TestWithParam<BoundaryCase> {};

TEST_P(LayerBoundary, LayerOneEndsWithinALargestGrainOfItsTop) {
  const BoundaryCase& c = GetParam();
  const Pack p = run(boundary_scene(c), 2);
  ASSERT_EQ(p.stats.stop_reason, StopReason::full);
  double highest_centre = -1.0, highest_point = -1.0;
  std::vector<double> upper_centres;
  std::size_t lower = 0, centres_above = 0;
  for (std::size_t g = 0; g < p.grains.size(); ++g) {
    const PackGrain& pg = p.grains[g];
    if (pg.layer == 1) {
      upper_centres.push_back(pg.cg[1]);
      continue;
    }
    ++lower;
    double lowest = pg.cg[1], highest = pg.cg[1];
    for (std::uint32_t v = 0; v < p.vertex_count(g); ++v) {
      lowest = std::min(lowest, p.vertex(g, v)[1]);
      highest = std::max(highest, p.vertex(g, v)[1]);
    }
    EXPECT_LE(lowest, c.top + c.d_max) << "grain " << g << " of layer 1 (top " << c.top << " mm)";
    centres_above += pg.cg[1] > c.top + c.d_max;
    highest_centre = std::max(highest_centre, pg.cg[1]);
    highest_point = std::max(highest_point, highest);
  }
  // No grain more than a largest grain above the top; the centres too, but for the odd grain
  // on a peak of the rough surface (centres up to 1.15 D above at the time of writing).
  EXPECT_LE(static_cast<double>(centres_above), 0.01 * static_cast<double>(lower)) << centres_above << " of " << lower;
  // Layer 1 filled its slab: it reaches its top, and holds at least the grains that a slab at
  // 50 % porosity holds (the mean grain's volume from the mean size).
  ASSERT_GT(lower, 0u);
  EXPECT_GT(highest_point, c.top);
  const double mean_d = 0.5 * (c.d_min + c.d_max);
  const double slab_grains = 0.5 * c.box * c.box * c.top / (3.14159265358979 / 6.0 * mean_d * mean_d * mean_d);
  EXPECT_GT(static_cast<double>(lower), 0.5 * slab_grains);
  // Layer 2 lies on it: most of its grains above layer 1's top.
  ASSERT_GT(upper_centres.size(), 0u);
  std::nth_element(upper_centres.begin(), upper_centres.begin() + upper_centres.size() / 4, upper_centres.end());
  EXPECT_GT(upper_centres[upper_centres.size() / 4], c.top);
  // The report says where layer 1's grains are.
  const PackAnalysis a = analyze(p);
  ASSERT_EQ(a.layers.size(), 2u);
  EXPECT_DOUBLE_EQ(a.layers[0].centres_highest_mm, highest_centre);
  EXPECT_DOUBLE_EQ(a.layers[0].grains_highest_mm, highest_point);
  EXPECT_GE(a.layers[0].grains_lowest_mm, -1e-9);
  EXPECT_LT(a.layers[0].grains_lowest_mm, c.d_max);
}

INSTANTIATE_TEST_SUITE_P(
    Grains, LayerBoundary,
    ::testing::Values(BoundaryCase{"coarse_stop", 3.0, 1.5, 0.2, 0.63, "stop", kTR},
                      BoundaryCase{"coarse_periodic", 3.0, 1.5, 0.2, 0.63, "periodic", kTR},
                      BoundaryCase{"fine_wall", 1.2, 0.6, 0.063, 0.125, "wall", kTR},
                      BoundaryCase{"fine_periodic", 1.2, 0.6, 0.063, 0.125, "periodic", kTR}),
    [](const auto& param_info) { return std::string(param_info.param.name); });

}  // namespace
}  // namespace s3d

// Rotation packs ("tr" and "trs" models) with each boundary mode, judged from their geometry
// alone: no interpenetration deeper than 1e-6 of a grain's size, and every grain that does not
// rest on the floor (or, with sides = "stop", a wall) rests on >= 3 contacts whose support polygon
// contains its CG's vertical projection.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "settle3d/simulation.h"
#include "tests/pack/pack_checks.h"

namespace s3d::test {
namespace {

struct PackCase {
  const char* name;
  const char* scene;
  SidesMode sides;
  FloorMode floor;
  bool sliding;
};

class RotationPackTest : public ::testing::TestWithParam<PackCase> {};

TEST_P(RotationPackTest, StableAndNotInterpenetrating) {
  const PackCase& c = GetParam();
  Scene scene = load_scene(std::string(SETTLE3D_SCENES) + "/" + c.scene);
  scene.sides = c.sides;
  scene.floor = c.floor;
  scene.sliding = c.sliding;
  const Pack pack = run_scene(scene);
  EXPECT_GE(pack.grains.size(), 1000u);
  EXPECT_EQ(pack.stats.forced_stops, 0u);
  expect_no_interpenetration(pack);
  expect_every_grain_stable(pack);
  RecordProperty("grains", static_cast<int>(pack.grains.size()));
}

// >= 1000 grains each: the 0.063-0.63 mm quartz models settle about 3000 grains in the box.
INSTANTIATE_TEST_SUITE_P(
    Modes, RotationPackTest,
    ::testing::Values(
        PackCase{"tr_stop", "quartz_fine_medium_tr.toml", SidesMode::stop, FloorMode::support, false},
        PackCase{"tr_wall", "quartz_fine_medium_tr.toml", SidesMode::wall, FloorMode::support, false},
        PackCase{"tr_periodic", "quartz_fine_medium_tr.toml", SidesMode::periodic, FloorMode::support, false},
        PackCase{"trs_stop", "quartz_fine_medium_trs.toml", SidesMode::stop, FloorMode::support, true},
        PackCase{"trs_wall", "quartz_fine_medium_trs.toml", SidesMode::wall, FloorMode::support, true},
        PackCase{"trs_periodic", "quartz_fine_medium_trs.toml", SidesMode::periodic, FloorMode::support, true},
        PackCase{"tr_floor_stop", "quartz_fine_medium_tr.toml", SidesMode::stop, FloorMode::stop, false},
        PackCase{"trs_floor_stop", "quartz_fine_medium_trs.toml", SidesMode::stop, FloorMode::stop, true}),
    [](const ::testing::TestParamInfo<PackCase>& p) { return std::string(p.param.name); });

// The layered scene of docs/scenes.md ("Layers") (coarse, medium, fine; periodic sides): checked like any rotation
// pack, and each layer below the last ends at its top: every grain of it reaches below its top
// plus its largest grain (before the surface rule, layer 3 began 0.4 mm above layer 2's top).
TEST(LayeredPack, FiningUpwardIsStableAndItsLayersEndAtTheirTops) {
  const Pack pack = run_scene(load_scene(std::string(SETTLE3D_SCENES) + "/fining_upward_tr.toml"));
  ASSERT_EQ(pack.scene.layers.size(), 3u);
  EXPECT_EQ(pack.stats.stop_reason, StopReason::full);
  EXPECT_EQ(pack.stats.forced_stops, 0u);
  expect_no_interpenetration(pack);
  expect_every_grain_stable(pack);
  std::vector<double> largest(3, 0.0);
  for (std::size_t l = 0; l < 3; ++l) {
    const Layer& layer = pack.scene.layers[l];
    for (std::uint32_t k = layer.first_kind; k < layer.first_kind + layer.kind_count; ++k)
      for (const SizeFraction& f : pack.scene.grains[k].fractions) largest[l] = std::max(largest[l], f.max_mm);
  }
  std::vector<std::size_t> per_layer(3, 0);
  for (std::size_t g = 0; g < pack.grains.size(); ++g) {
    const std::uint32_t l = pack.grains[g].layer;
    ++per_layer[l];
    if (l == 2) continue;
    double lowest = pack.grains[g].cg[1];
    for (std::uint32_t v = 0; v < pack.vertex_count(g); ++v) lowest = std::min(lowest, pack.vertex(g, v)[1]);
    EXPECT_LE(lowest, pack.scene.layers[l].top_mm + largest[l]) << "grain " << g << " of layer " << l + 1;
  }
  // A 4 x 4 x 1.2 mm slab holds about 40 grains of 0.63-1 mm, the others hundreds.
  EXPECT_GT(per_layer[0], 20u);
  for (std::size_t l = 1; l < 3; ++l) EXPECT_GT(per_layer[l], 200u) << "layer " << l + 1;
}

}  // namespace
}  // namespace s3d::test

// Every bad input is refused before any work with a message naming the file, the line and the key
// and saying what is wrong, and exit code 2 (issue: scene files, command line).
#include <gtest/gtest.h>

#include <vector>

#include "tests/cli/cli_runner.h"

namespace s3d::test {
namespace {

const std::string kGood = R"([box]
size = [3.0, 3.0, 3.0]

[run]
seed = 1
max_grains = 100000
refinement = 1
processes = ["translation"]
friction_angle = 30.0

[[grain]]
type = "quartz"
density = 2.65
mass_percent = { medium_sand = 100.0 }
)";

// Three beds: medium sand to 1 mm, fine sand (with rotation) to 2 mm, then feldspar to the top.
const std::string kLayered = R"([box]
size = [3.0, 3.0, 3.0]

[run]
processes = ["translation"]

[[layer]]
top = 1.0
[[layer.grain]]
type = "quartz"
mass_percent = { medium_sand = 100.0 }

[[layer]]
top = 2.0
processes = ["translation", "rotation"]
[[layer.grain]]
type = "quartz"
mass_percent = { fine_sand = 100.0 }

[[layer]]
[[layer.grain]]
type = "feldspar"
mass_percent = { medium_sand = 100.0 }
)";

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

struct BadScene {
  const char* name;
  std::string text;
  const char* line;      // ":<line>:" expected in the message, or "" when no line applies
  const char* key;       // key named in the message
  const char* what;      // part of the explanation
};

class BadSceneTest : public ::testing::TestWithParam<BadScene> {};

TEST_P(BadSceneTest, ValidateAndRunRefuseWithLocatedMessage) {
  const BadScene& c = GetParam();
  ScratchDir dir(std::string("bad_") + c.name);
  const auto scene = dir / "scene.toml";
  write_text(scene, c.text);
  for (const char* verb : {"validate", "run"}) {
    std::string args = std::string(verb) + " '" + scene.string() + "'";
    if (std::string(verb) == "run") args += " -o '" + (dir / "out").string() + "'";
    const CommandResult r = run_settle3d(args, dir.path());
    EXPECT_EQ(r.exit_code, 2) << verb << ": " << r.err;
    EXPECT_NE(r.err.find(scene.string() + c.line), std::string::npos) << verb << ": " << r.err;
    EXPECT_NE(r.err.find(c.key), std::string::npos) << verb << ": " << r.err;
    EXPECT_NE(r.err.find(c.what), std::string::npos) << verb << ": " << r.err;
    // Refused before any work: no output folder was made.
    EXPECT_FALSE(std::filesystem::exists(dir / "out")) << verb;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Scenes, BadSceneTest,
    ::testing::Values(
        BadScene{"unknown_key", replace(kGood, "seed = 1", "sed = 1"), ":5:", "run.sed", "unknown key"},
        BadScene{"unknown_table", kGood + "\n[analysis]\nx = 1\n", ":16:", "analysis", "unknown key"},
        BadScene{"unknown_type", replace(kGood, "\"quartz\"", "\"granite\""), ":12:", "grain[0].type",
                 "unknown grain type \"granite\""},
        BadScene{"wrong_type", replace(kGood, "refinement = 1", "refinement = \"one\""), ":7:",
                 "run.refinement", "must be an integer, got a string"},
        BadScene{"wrong_type_array", replace(kGood, "size = [3.0, 3.0, 3.0]", "size = 3.0"), ":2:",
                 "box.size", "must be an array of 3 numbers"},
        BadScene{"zero_size", replace(kGood, "size = [3.0, 3.0, 3.0]", "size = [3.0, 0.0, 3.0]"), ":2:",
                 "box.size", "must be positive"},
        BadScene{"negative_density", replace(kGood, "density = 2.65", "density = -2.65"), ":13:",
                 "grain[0].density", "must be positive"},
        BadScene{"percent_sum", replace(kGood, "medium_sand = 100.0", "medium_sand = 99.9"), ":11:",
                 "mass_percent", "sum to 99.9, not 100"},
        BadScene{"grain_too_large",
                 replace(replace(kGood, "size = [3.0, 3.0, 3.0]", "size = [1.0, 3.0, 3.0]"),
                         "medium_sand = 100.0", "coarse_sand = 100.0"),
                 ":11:", "grain[0]", "does not fit into the box"},
        BadScene{"refinement_range", replace(kGood, "refinement = 1", "refinement = 6"), ":7:",
                 "run.refinement", "from 0 (icosahedron) to 5, got 6"},
        BadScene{"unknown_process", replace(kGood, "[\"translation\"]", "[\"translation\", \"tumbling\"]"),
                 ":8:", "run.processes[1]", "unknown process \"tumbling\""},
        BadScene{"unknown_fraction", replace(kGood, "medium_sand", "sand"), ":14:",
                 "grain[0].mass_percent.sand", "unknown DIN 4022 fraction"},
        BadScene{"not_toml", "this is = = not toml\n", ":1:", "not valid TOML", ""},
        BadScene{"empty_file", "", ":1:", "box", "missing"},
        BadScene{"layer_tops_not_increasing", replace(kLayered, "top = 2.0", "top = 0.5"), ":14:", "layer[1].top",
                 "must lie above the layer below's top (1 mm), got 0.5"},
        BadScene{"layer_top_above_box", replace(kLayered, "top = 2.0", "top = 3.5"), ":14:", "layer[1].top",
                 "must lie below the box top"},
        BadScene{"last_layer_with_top", replace(kLayered, "[[layer]]\n[[layer.grain]]", "[[layer]]\ntop = 2.5\n[[layer.grain]]"),
                 ":21:", "layer[2].top", "the last layer fills the box to its top (3 mm)"},
        BadScene{"layer_without_top", replace(kLayered, "top = 1.0\n", ""), ":7:", "layer[0].top", "missing"},
        // A layer thinner than its smallest grains gave porosities like -4e250 %.
        BadScene{"layer_thinner_than_its_grains", replace(kLayered, "top = 1.0", "top = 1e-300"), ":8:", "layer[0].top",
                 "thinner than its smallest grains (0.2 mm)"},
        BadScene{"last_layer_thinner_than_its_grains", replace(kLayered, "top = 2.0", "top = 2.9"), ":", "layer[2]",
                 "thinner than its smallest grains (0.2 mm)"},
        BadScene{"layer_and_grain", kLayered + "\n[[grain]]\ntype = \"quartz\"\nmass_percent = { medium_sand = 100.0 }\n",
                 ":7:", "layer", "give either [[grain]] tables"},
        BadScene{"layer_percent_sum", replace(kLayered, "fine_sand = 100.0", "fine_sand = 90.0"), ":16:",
                 "layer[1].grain[].mass_percent", "of the layer sum to 90, not 100"},
        BadScene{"layer_unknown_key", replace(kLayered, "top = 1.0", "top = 1.0\ndepth = 2"), ":9:", "layer[0].depth",
                 "unknown key"},
        BadScene{"layer_without_grains", replace(kLayered, "[[layer.grain]]\ntype = \"feldspar\"\nmass_percent = { medium_sand = 100.0 }\n", ""),
                 ":20:", "layer[2].grain", "missing"},
        BadScene{"layer_processes", replace(kLayered, "[\"translation\", \"rotation\"]", "[\"rotation\"]"), ":15:",
                 "layer[1].processes", "must include \"translation\""}),
    [](const ::testing::TestParamInfo<BadScene>& param) { return std::string(param.param.name); });

TEST(BadInput, UnreadableSceneFile) {
  ScratchDir dir("unreadable");
  const auto missing = dir / "missing.toml";
  for (const auto& path : {missing, dir.path()}) {
    const CommandResult r = run_settle3d("validate '" + path.string() + "'", dir.path());
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find(path.string()), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("cannot read"), std::string::npos) << r.err;
  }
}

// --on: a pack of another box, a missing pack, and --on beside --resume are refused, exit 2,
// naming the pack; nothing is written.
TEST(BadInput, DepositOnAPackOfAnotherBox) {
  ScratchDir dir("on_other_box");
  const auto base_scene = dir / "base.toml";
  write_text(base_scene, replace(replace(kGood, "size = [3.0, 3.0, 3.0]", "size = [2.0, 1.0, 2.0]"), "max_grains = 100000",
                                 "max_grains = 20"));
  const CommandResult base = run_settle3d("run '" + base_scene.string() + "' -o '" + (dir / "base").string() + "' --quiet", dir.path());
  ASSERT_EQ(base.exit_code, 0) << base.err;
  const auto scene = dir / "scene.toml";
  write_text(scene, kGood);
  const std::string pack = (dir / "base" / "pack.s3d").string();
  const CommandResult r = run_settle3d("run '" + scene.string() + "' -o '" + (dir / "out").string() + "' --on '" + pack + "'", dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(pack + ": cannot deposit"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("same origin and x, z size"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "pack.s3d"));
  const std::string missing = (dir / "nothing.s3d").string();
  const CommandResult m = run_settle3d("run '" + scene.string() + "' -o '" + (dir / "out").string() + "' --on '" + missing + "'", dir.path());
  EXPECT_EQ(m.exit_code, 2) << m.err;
  EXPECT_NE(m.err.find(missing + ": cannot read the pack file (no such file)"), std::string::npos) << m.err;
  // --resume with --on.
  const CommandResult both = run_settle3d("run '" + base_scene.string() + "' --resume '" + (dir / "base").string() + "' --on '" + pack + "'", dir.path());
  EXPECT_EQ(both.exit_code, 2) << both.err;
}

// --on: the new layers must have room above the pack. A box no taller than the pack's gave a
// layer at -nan % porosity, a layer top below the pack's top an inverted slab at 100 %.
TEST(BadInput, DepositOnAPackNeedsRoomAboveIt) {
  ScratchDir dir("on_no_room");
  const auto base_scene = dir / "base.toml";
  write_text(base_scene, replace(replace(kGood, "size = [3.0, 3.0, 3.0]", "size = [2.0, 1.0, 2.0]"), "max_grains = 100000",
                                 "max_grains = 20"));
  const CommandResult base = run_settle3d("run '" + base_scene.string() + "' -o '" + (dir / "base").string() + "' --quiet", dir.path());
  ASSERT_EQ(base.exit_code, 0) << base.err;
  const std::string pack = (dir / "base" / "pack.s3d").string();
  struct Case {
    std::string scene, message;
  };
  const std::string layered = replace(replace(replace(kLayered, "size = [3.0, 3.0, 3.0]", "size = [2.0, 3.0, 2.0]"),
                                              "top = 1.0", "top = 0.8"),
                                      "top = 2.0", "top = 2.2");
  for (const Case& c : std::vector<Case>{
           {replace(kGood, "size = [3.0, 3.0, 3.0]", "size = [2.0, 1.0, 2.0]"),
            "the scene's box is 1 mm tall, no taller than the pack's (1 mm)"},
           {layered, "layer[0].top = 0.8 mm lies at or below the pack's top (1 mm)"}}) {
    const auto scene = dir / "upper.toml";
    write_text(scene, c.scene);
    const CommandResult r =
        run_settle3d("run '" + scene.string() + "' -o '" + (dir / "out").string() + "' --on '" + pack + "'", dir.path());
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find(pack + ": cannot deposit"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "out" / "pack.s3d"));
  }
}

// diagenesis: bad options and packs are refused before any file is written, exit 2.
TEST(BadInput, DiagenesisOptions) {
  ScratchDir dir("diagenesis_options");
  const auto scene = dir / "scene.toml";
  write_text(scene, replace(replace(kGood, "size = [3.0, 3.0, 3.0]", "size = [1.5, 1.5, 1.5]"), "max_grains = 100000",
                            "max_grains = 30"));
  ASSERT_EQ(run_settle3d("run '" + scene.string() + "' -o '" + (dir / "p").string() + "' --quiet", dir.path()).exit_code, 0);
  const std::string pack = "'" + (dir / "p" / "pack.s3d").string() + "'";
  const std::string out = " -o '" + (dir / "out").string() + "'";
  struct Case {
    std::string args, expect;
  };
  for (const Case& c : std::vector<Case>{
           {pack + out + " --compaction 1.5", "--compaction: must be a bulk-volume reduction"},
           {pack + out + " --quartz-cement 0.1 --porosity 0.2", "give one"},
           // (--force: the small pack fills a tenth of its box, which is refused first otherwise)
           {pack + out + " --porosity 0.95 --force", "already without cement"},
           {pack + out + " --voxel 0.00005", "more than --max-memory"},
           {pack + out + " --voxel 0.02 --clay-coat 0.001", "thinner than one voxel"},
           {"'" + (dir / "none.s3d").string() + "'" + out, "none.s3d: cannot read the pack file"}}) {
    const CommandResult r = run_settle3d("diagenesis " + c.args, dir.path());
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.args << "\n" << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "diagenesis.json"));
}

TEST(BadInput, BadCommandLineValues) {
  ScratchDir dir("cli_values");
  const auto scene = dir / "scene.toml";
  write_text(scene, kGood);
  std::string s = scene.string();  // quoted; built in steps (GCC 12 -Wrestrict false positive)
  s.insert(0, 1, '\'');
  s += '\'';
  const std::string out = " -o '" + (dir / "out").string() + "'";
  for (const std::string& args : std::vector<std::string>{"run " + s + out + " --threads 0", "run " + s + out + " --max-grains -3",
                                 "run " + s + out + " --seed abc", "run " + s, "frobnicate",
                                 "run " + s + out + " --bogus"}) {
    const CommandResult r = run_settle3d(args, dir.path());
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_NE(r.err.find("error"), std::string::npos) << args << "\n" << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

// A range is said in words, not as CLI11's "Value 0 not in range 0.000000 to 1797693...".
TEST(BadInput, RangesAreSaidInWords) {
  ScratchDir dir("cli_ranges");
  const auto scene = dir / "scene.toml";
  write_text(scene, kGood);
  const std::string s = "run '" + scene.string() + "' -o '" + (dir / "out").string() + "'";
  struct Case {
    std::string args, message;
  };
  for (const Case& c : std::vector<Case>{{s + " --max-grains 0", "--max-grains: must be > 0, not 0"},
                                         {s + " --seed -1", "--seed: must be >= 0, not -1"},
                                         {s + " --trace-grain nan", "--trace-grain: must be a finite number >= 0"}}) {
    const CommandResult r = run_settle3d(c.args, dir.path());
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_EQ(r.err.find("179769"), std::string::npos) << c.args << "\n" << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

TEST(BadInput, RefusedRunKeepsEarlierOutput) {
  ScratchDir dir("keeps_output");
  std::filesystem::create_directories(dir / "out");
  write_text(dir / "out" / "report.json", "earlier report\n");
  const auto scene = dir / "scene.toml";
  write_text(scene, replace(kGood, "refinement = 1", "refinement = 9"));
  const CommandResult r =
      run_settle3d("run '" + scene.string() + "' -o '" + (dir / "out").string() + "'", dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(read_text(dir / "out" / "report.json"), "earlier report\n");
}

TEST(Cli, HelpAndValidateSucceed) {
  ScratchDir dir("help");
  const CommandResult help = run_settle3d("--help", dir.path());
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("run"), std::string::npos);
  EXPECT_NE(help.out.find("validate"), std::string::npos);
  const auto scene = dir / "scene.toml";
  write_text(scene, kGood);
  const CommandResult ok = run_settle3d("validate '" + scene.string() + "'", dir.path());
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_NE(ok.out.find("ok"), std::string::npos);
}

// A pack most of whose grains stand above the box (translation alone: each long grain stops
// where it first touches) is said on stderr with its cause, also with --quiet, and kept in
// report.json; an ordinary pack (a third of its grains above the top, as the full rule leaves
// them in a small box) has no warning.
TEST(RunWarnings, TowersAboveTheBoxAreSaidWithTheirCause) {
  ScratchDir dir("towers");
  const auto scene = dir / "towers.toml";
  write_text(scene, R"([box]
size = [0.4, 1.0, 0.4]
[run]
seed = 1
processes = ["translation"]
[[grain]]
type = "quartz"
shape = "ellipsoid"
axis_ratios = [1.0, 0.15, 0.15]
fractions = [{ min = 0.04, max = 0.05, mass_percent = 100.0 }]
)");
  const CommandResult r = run_settle3d("run '" + scene.string() + "' -o '" + (dir / "out").string() + "' --quiet", dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("lie entirely outside the box"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("add \"rotation\""), std::string::npos) << r.err;
  const std::string report = read_text(dir / "out" / "report.json");
  const std::size_t w = report.find("\"warnings\": [");
  ASSERT_NE(w, std::string::npos);
  EXPECT_NE(report.find("lie entirely outside the box", w), std::string::npos);

  write_text(scene, kGood);
  const CommandResult ok = run_settle3d("run '" + scene.string() + "' -o '" + (dir / "ok").string() + "'", dir.path());
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_EQ(ok.err.find("warning"), std::string::npos) << ok.err;
  EXPECT_NE(read_text(dir / "ok" / "report.json").find("\"warnings\": []"), std::string::npos);
}

// `run --outputs` picks the viewer files beside pack.s3d and report.json (always written): the
// ones named and no others, an earlier run's other viewer files removed; a bad name is refused
// before anything is settled.
TEST(RunOutputs, TheViewerFilesNamedAndNoOthers) {
  ScratchDir dir("outputs");
  const auto scene = dir / "scene.toml";
  write_text(scene, replace(kGood, "max_grains = 100000", "max_grains = 30"));
  const auto run = [&](const std::string& extra) {
    return run_settle3d("run '" + scene.string() + "' -o '" + (dir / "out").string() + "' --overwrite " + extra, dir.path());
  };
  const auto exists = [&](const char* name) { return std::filesystem::exists(dir / "out" / name); };
  CommandResult r = run("");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(exists("pack.obj") && exists("pack.wrl") && exists("pack.ply") && !exists("pack.vtp"));  // auto, 30 grains
  EXPECT_EQ(read_text(dir / "out" / "pack.ply").rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  r = run("--outputs vtp");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(exists("pack.s3d") && exists("report.json") && exists("pack.vtp"));
  EXPECT_FALSE(exists("pack.obj") || exists("pack.wrl") || exists("pack.ply"));
  EXPECT_NE(r.out.find("(also pack.vtp;"), std::string::npos) << r.out;
  EXPECT_EQ(read_text(dir / "out" / "pack.vtp").rfind("<?xml", 0), 0u);
  r = run("--outputs obj,wrl,vtp");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(exists("pack.obj") && exists("pack.wrl") && exists("pack.vtp"));
  r = run("--outputs none");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(exists("pack.s3d") && exists("report.json"));
  EXPECT_FALSE(exists("pack.obj") || exists("pack.wrl") || exists("pack.vtp") || exists("pack.ply"));
  std::filesystem::remove_all(dir / "out");
  r = run("--outputs obj,glb");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--outputs: 'glb' is not a viewer file"), std::string::npos) << r.err;
  EXPECT_FALSE(exists("pack.s3d"));
}

}  // namespace
}  // namespace s3d::test

// Bad shape files (issue 10): each is refused before any work, with a message that names the
// scene file, its line and key, the shape file (and the shape in it) and what is wrong; exit 2.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "tests/cli/cli_runner.h"

namespace s3d::test {
namespace {

namespace fs = std::filesystem;

constexpr const char* kCube = R"(o cube
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
f 1 4 3 2
f 5 6 7 8
f 1 2 6 5
f 2 3 7 6
f 3 4 8 7
f 4 1 5 8
)";

std::string scene_with(const std::string& shape) {
  return "[box]\nsize = [3.0, 3.0, 3.0]\n[run]\nprocesses = [\"translation\"]\n\n[[grain]]\ntype = \"quartz\"\nshape = \"" +
         shape + "\"\nmass_percent = { medium_sand = 100.0 }\n";
}

struct BadShape {
  const char* name;
  const char* file;              // written into the scratch folder ("" = none)
  std::string content;           // its text ("sparse:N" = a binary STL of N zero triangles)
  std::vector<std::string> says;  // all in the message
};

std::string without_last_face(std::string obj) {
  obj.erase(obj.rfind("f 4 1 5 8"));
  return obj;
}

std::string inverted(const std::string& obj) {
  // Reverse every face's corner order: a cube whose faces point inward.
  std::istringstream in(obj);
  std::string out, line;
  while (std::getline(in, line)) {
    if (line.rfind("f ", 0) == 0) {
      std::istringstream f(line.substr(2));
      std::vector<std::string> c;
      for (std::string t; f >> t;) c.push_back(t);
      line = "f";
      for (auto it = c.rbegin(); it != c.rend(); ++it) line += " " + *it;
    }
    out += line + "\n";
  }
  return out;
}

// Two cubes in one shape, the second moved by half an edge: their faces cross.
std::string two_overlapping_cubes() {
  std::string second;
  std::istringstream in(kCube);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("v ", 0) == 0) {
      std::istringstream v(line.substr(2));
      double x, y, z;
      v >> x >> y >> z;
      second += "v " + std::to_string(x + 0.5) + " " + std::to_string(y + 0.5) + " " + std::to_string(z + 0.5) + "\n";
    } else if (line.rfind("f ", 0) == 0) {
      std::istringstream f(line.substr(2));
      second += "f";
      for (int i; f >> i;) second += " " + std::to_string(i + 8);
      second += "\n";
    }
  }
  return std::string(kCube) + second;
}

class BadShapeTest : public ::testing::TestWithParam<BadShape> {};

TEST_P(BadShapeTest, RefusedWithItsMessage) {
  const BadShape& c = GetParam();
  ScratchDir dir(std::string("bad_shape_") + c.name);
  if (*c.file) {
    const fs::path file = dir / c.file;
    if (c.content.rfind("sparse:", 0) == 0) {
      // A binary STL that really has that many triangles (all zero): the size matches its header,
      // but a sparse file costs no disk.
      const std::uint64_t n = std::stoull(c.content.substr(7));
      {
        std::ofstream out(file, std::ios::binary);
        out << std::string(80, ' ');
        for (int k = 0; k < 4; ++k) out.put(static_cast<char>((n >> (8 * k)) & 0xFF));
      }
      fs::resize_file(file, 84 + 50 * n);
    } else {
      write_text(file, c.content);
    }
  }
  write_text(dir / "scene.toml", scene_with(*c.file ? c.file : "nowhere/grain.obj"));
  for (const char* command : {"validate", "run"}) {
    const std::string args = std::string(command) + " '" + (dir / "scene.toml").string() + "'" +
                             (std::string(command) == "run" ? " -o '" + (dir / "out").string() + "'" : "");
    const CommandResult r = run_settle3d(args, dir.path());
    EXPECT_EQ(r.exit_code, 2) << command << ": " << r.err;
    for (const std::string& s : std::vector<std::string>{"scene.toml:8:", "grain[0].shape"})
      EXPECT_NE(r.err.find(s), std::string::npos) << command << ": wants \"" << s << "\" in: " << r.err;
    for (const std::string& s : c.says) EXPECT_NE(r.err.find(s), std::string::npos) << command << ": wants \"" << s << "\" in: " << r.err;
  }
  EXPECT_FALSE(fs::exists(dir / "out"));
}

INSTANTIATE_TEST_SUITE_P(
    Files, BadShapeTest,
    ::testing::Values(
        BadShape{"not_closed", "open.obj", without_last_face(kCube), {"open.obj: shape 1", "not closed (4 boundary edges)"}},
        BadShape{"inverted", "inside_out.obj", inverted(kCube), {"inside_out.obj: shape 1", "inverted"}},
        BadShape{"self_intersecting", "crossed.obj", two_overlapping_cubes(), {"crossed.obj: shape 1", "self-intersecting"}},
        BadShape{"empty", "empty.obj", "", {"empty.obj", "empty file"}},
        BadShape{"no_faces", "points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n", {"points.obj", "no triangles"}},
        BadShape{"nan", "nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
                 {"nan.obj: line 1", "finite"}},
        BadShape{"ten_million_triangles", "huge.stl", "sparse:10000000", {"huge.stl", "10000000 triangles, more than the limit"}},
        BadShape{"missing", "", "", {"nowhere/grain.obj", "no such file"}},
        BadShape{"bad_index", "index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", {"index.obj: line 4", "9"}}),
    [](const ::testing::TestParamInfo<BadShape>& p) { return std::string(p.param.name); });

// Keys of another shape family are refused rather than ignored, and a misspelt family named.
TEST(BadShapeKeys, FamilyKeysAndUnknownFamilies) {
  ScratchDir dir("bad_shape_keys");
  struct Case {
    std::string scene, says;
  };
  const std::string base = scene_with("ellipsoid");
  const auto with = [&](const std::string& from, const std::string& to) {
    std::string s = base;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  for (const Case& c : std::vector<Case>{
           {with("shape = \"ellipsoid\"", "shape = \"elipsoid\""), "unknown shape \"elipsoid\""},
           {with("shape = \"ellipsoid\"", "shape = \"ellipsoid\"\nblockiness = 3"), "applies to shape = \"superellipsoid\" only"},
           {with("shape = \"ellipsoid\"", "shape = \"superellipsoid\"\nblockiness = 0.5"), "must be from 1"},
           {with("shape = \"ellipsoid\"", "shape = \"sand_grain\"\nroundness = 2"), "must be in [0, 1]"},
           {with("shape = \"ellipsoid\"", "shape = \"g.obj\"\nrefinement = 3"), "a file's shapes have their own meshes"},
           {with("shape = \"ellipsoid\"", "shape = \"ellipsoid\"\nclamp = [0.8, 0.8, 0.8]"), "the morphed icosphere"}}) {
    write_text(dir / "scene.toml", c.scene);
    const CommandResult r = run_settle3d("validate '" + (dir / "scene.toml").string() + "'", dir.path());
    EXPECT_EQ(r.exit_code, 2) << c.scene << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << "wants \"" << c.says << "\" in: " << r.err;
    EXPECT_NE(r.err.find("scene.toml:"), std::string::npos) << r.err;
  }
}

}  // namespace
}  // namespace s3d::test

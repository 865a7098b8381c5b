// Grain shapes from files and parametric families (engine/grains/shape_mesh.h): OBJ and STL
// round trips, every refusal with its message, the solid checks, convex hulls against brute
// force, decimation's bound and loss, and the families' volumes and convexity.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <numbers>
#include <set>
#include <string>
#include <unistd.h>

#include "icosphere.h"
#include "rng.h"
#include "shape_mesh.h"
#include "topology.h"

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace s3d {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = std::numbers::pi;

// ---- meshes built by hand -----------------------------------------------------------------------

// A right prism over a counter-clockwise polygon (x, y) with the given cap triangulation, from
// z = 0 to z = height: the cube, the cylinder and the L-shaped prism.
ShapeMesh prism(const std::vector<std::array<double, 2>>& polygon,
                const std::vector<std::array<std::uint32_t, 3>>& cap, double height, std::string name) {
  ShapeMesh m;
  m.name = std::move(name);
  const auto n = static_cast<std::uint32_t>(polygon.size());
  for (const auto& p : polygon) m.vertices.push_back({p[0], p[1], 0.0});
  for (const auto& p : polygon) m.vertices.push_back({p[0], p[1], height});
  for (const auto& t : cap) {
    m.triangles.push_back({{t[0], t[2], t[1]}});              // bottom, seen from below
    m.triangles.push_back({{t[0] + n, t[1] + n, t[2] + n}});  // top
  }
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t j = (i + 1) % n;
    m.triangles.push_back({{i, j, j + n}});
    m.triangles.push_back({{i, j + n, i + n}});
  }
  return m;
}

ShapeMesh cube() { return prism({{0, 0}, {1, 0}, {1, 1}, {0, 1}}, {{0, 1, 2}, {0, 2, 3}}, 1.0, "cube"); }

ShapeMesh tetrahedron() {
  ShapeMesh m;
  m.name = "tetrahedron";
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.triangles = {{{0, 2, 1}}, {{0, 1, 3}}, {{0, 3, 2}}, {{1, 2, 3}}};
  return m;
}

// A regular n-gon prism; caps fanned from the first corner, so no centre vertex.
ShapeMesh cylinder(int sides) {
  std::vector<std::array<double, 2>> polygon;
  for (int k = 0; k < sides; ++k)
    polygon.push_back({std::cos(2 * kPi * k / sides), std::sin(2 * kPi * k / sides)});
  std::vector<std::array<std::uint32_t, 3>> cap;
  for (std::uint32_t k = 1; k + 1 < static_cast<std::uint32_t>(sides); ++k) cap.push_back({0, k, k + 1});
  return prism(polygon, cap, 2.0, "cylinder");
}

// L-shaped cross-section (2 x 2 with a 1 x 1 notch), fanned from the reflex corner (1, 1).
ShapeMesh l_prism() {
  return prism({{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}}, {{3, 4, 5}, {3, 5, 0}, {3, 0, 1}, {3, 1, 2}},
               1.0, "L prism");
}

ShapeMesh translated(ShapeMesh m, Vec3 d) {
  for (Vec3& v : m.vertices) v += d;
  return m;
}

// Both meshes as one shape (vertices not shared).
ShapeMesh combined(const ShapeMesh& a, const ShapeMesh& b) {
  ShapeMesh m = a;
  const auto offset = static_cast<std::uint32_t>(a.vertices.size());
  m.vertices.insert(m.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (Triangle t : b.triangles) m.triangles.push_back({{t.v[0] + offset, t.v[1] + offset, t.v[2] + offset}});
  return m;
}

// Merges vertices with equal coordinates (for hand-built meshes meant to share vertices).
ShapeMesh welded(const ShapeMesh& m) {
  ShapeMesh out;
  std::map<std::array<double, 3>, std::uint32_t> index;
  std::vector<std::uint32_t> remap;
  for (const Vec3& v : m.vertices) {
    const auto [it, inserted] =
        index.emplace(std::array{v.x, v.y, v.z}, static_cast<std::uint32_t>(out.vertices.size()));
    if (inserted) out.vertices.push_back(v);
    remap.push_back(it->second);
  }
  for (Triangle t : m.triangles) out.triangles.push_back({{remap[t.v[0]], remap[t.v[1]], remap[t.v[2]]}});
  return out;
}

ShapeMesh icosphere_shape(int level) {
  const Icosphere ico = make_icosphere(level);
  return {"icosphere", "", ico.vertices, ico.topology.triangles};
}

// A sphere of 6 * 2 * n^2 triangles from a cube whose faces are n x n grids, pushed out to the
// unit sphere: n = 92 gives 101 568 triangles for the timing test.
ShapeMesh cube_sphere(int n) {
  std::map<std::array<int, 3>, std::uint32_t> index;
  ShapeMesh m;
  auto vertex = [&](std::array<int, 3> p) {
    const auto [it, inserted] = index.emplace(p, static_cast<std::uint32_t>(m.vertices.size()));
    if (inserted)
      m.vertices.push_back(
          kern::normalized({2.0 * p[0] / n - 1.0, 2.0 * p[1] / n - 1.0, 2.0 * p[2] / n - 1.0}));
    return it->second;
  };
  // Per face: the fixed axis and its value, and two in-face axes whose cross product points out.
  struct Face {
    int fixed, value, u, v;
  };
  const Face faces[6] = {{0, n, 1, 2}, {0, 0, 2, 1}, {1, n, 2, 0}, {1, 0, 0, 2}, {2, n, 0, 1}, {2, 0, 1, 0}};
  for (const Face& f : faces)
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        auto at = [&](int a, int b) {
          std::array<int, 3> p{};
          p[f.fixed] = f.value;
          p[f.u] = a;
          p[f.v] = b;
          return vertex(p);
        };
        const std::uint32_t p00 = at(i, j), p10 = at(i + 1, j), p11 = at(i + 1, j + 1), p01 = at(i, j + 1);
        m.triangles.push_back({{p00, p10, p11}});
        m.triangles.push_back({{p00, p11, p01}});
      }
  return m;
}

// ---- files --------------------------------------------------------------------------------------

class ShapeFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("settle3d_shape_files_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path file(const std::string& name) const { return dir_ / name; }
  fs::path write_text(const std::string& name, const std::string& text) const {
    std::ofstream(file(name), std::ios::binary) << text;
    return file(name);
  }
  fs::path dir_;
};

void write_ascii_stl(const fs::path& path, std::span<const ShapeMesh> shapes) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  for (const ShapeMesh& s : shapes) {
    std::fprintf(f, "solid %s\n", s.name.c_str());
    for (const Triangle& t : s.triangles) {
      std::fprintf(f, "  facet normal 0 0 0\n    outer loop\n");
      for (std::uint32_t v : t.v)
        std::fprintf(f, "      vertex %.17g %.17g %.17g\n", s.vertices[v].x, s.vertices[v].y,
                     s.vertices[v].z);
      std::fprintf(f, "    endloop\n  endfacet\n");
    }
    std::fprintf(f, "endsolid %s\n", s.name.c_str());
  }
  std::fclose(f);
}

void write_binary_stl(const fs::path& path, const ShapeMesh& s, const std::string& header_text = "settle3d") {
  std::string bytes(80, ' ');
  bytes.replace(0, std::min<std::size_t>(header_text.size(), 80), header_text.substr(0, 80));
  auto put_u32 = [&](std::uint32_t v) {
    for (int k = 0; k < 4; ++k) bytes += static_cast<char>((v >> (8 * k)) & 0xFF);
  };
  auto put_float = [&](double v) { put_u32(std::bit_cast<std::uint32_t>(static_cast<float>(v))); };
  put_u32(static_cast<std::uint32_t>(s.triangles.size()));
  for (const Triangle& t : s.triangles) {
    for (int k = 0; k < 3; ++k) put_float(0.0);
    for (std::uint32_t v : t.v) {
      put_float(s.vertices[v].x);
      put_float(s.vertices[v].y);
      put_float(s.vertices[v].z);
    }
    bytes += std::string(2, '\0');
  }
  std::ofstream(path, std::ios::binary) << bytes;
}

// Through a volatile float: Debian's GCC 12.2 at -O2 vectorises the plain loop
// `v = {float(v.x), float(v.y), float(v.z)}` and drops the rounding (seen on this machine with a
// four-line program), which made the round trip look inexact.
double to_float(double x) {
  volatile float f = static_cast<float>(x);
  return f;
}

ShapeMesh rounded_to_float(ShapeMesh m) {
  for (Vec3& v : m.vertices) v = {to_float(v.x), to_float(v.y), to_float(v.z)};
  return m;
}

std::vector<ShapeMesh> round_trip_shapes() {
  return {cube(), tetrahedron(), cylinder(24), superellipsoid_shape(2, {1.0, 0.8, 0.6}, 4.0)};
}

void expect_same_solid(const ShapeMesh& read, const ShapeMesh& written) {
  EXPECT_EQ(read.vertices.size(), written.vertices.size()) << written.name;
  EXPECT_EQ(read.triangles.size(), written.triangles.size()) << written.name;
  const double v_read = shape_properties(read).volume, v_written = shape_properties(written).volume;
  EXPECT_NEAR(v_read, v_written, 1e-12 * v_written) << written.name;
  EXPECT_NO_THROW(check_shape(read, read.origin)) << written.name;
}

TEST_F(ShapeFiles, ObjRoundTripIsExact) {
  const std::vector<ShapeMesh> shapes = round_trip_shapes();
  write_obj(file("shapes.obj"), shapes);
  const std::vector<ShapeMesh> read = read_shape_file(file("shapes.obj"));
  ASSERT_EQ(read.size(), shapes.size());
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    expect_same_solid(read[i], shapes[i]);
    EXPECT_EQ(read[i].name, shapes[i].name);
    EXPECT_EQ(read[i].origin, file("shapes.obj").string() + ": shape " + std::to_string(i + 1));
    // Shortest round-trip numbers and the vertices' file order: the same doubles, same indices.
    for (std::size_t v = 0; v < shapes[i].vertices.size(); ++v) {
      EXPECT_EQ(read[i].vertices[v].x, shapes[i].vertices[v].x);
      EXPECT_EQ(read[i].vertices[v].y, shapes[i].vertices[v].y);
      EXPECT_EQ(read[i].vertices[v].z, shapes[i].vertices[v].z);
    }
    for (std::size_t t = 0; t < shapes[i].triangles.size(); ++t)
      for (int k = 0; k < 3; ++k) EXPECT_EQ(read[i].triangles[t].v[k], shapes[i].triangles[t].v[k]);
  }
}

TEST_F(ShapeFiles, AsciiStlRoundTripWeldsCorners) {
  const std::vector<ShapeMesh> shapes = round_trip_shapes();
  write_ascii_stl(file("shapes.stl"), shapes);
  const std::vector<ShapeMesh> read = read_shape_file(file("shapes.stl"));
  ASSERT_EQ(read.size(), shapes.size());  // one shape per solid
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    expect_same_solid(read[i], shapes[i]);
    EXPECT_EQ(read[i].name, shapes[i].name);
  }
}

TEST_F(ShapeFiles, BinaryStlRoundTripInFloat) {
  for (const ShapeMesh& shape : round_trip_shapes()) {
    const ShapeMesh in_float = rounded_to_float(shape);  // what binary STL can hold
    write_binary_stl(file("shape.stl"), in_float);
    const std::vector<ShapeMesh> read = read_shape_file(file("shape.stl"));
    ASSERT_EQ(read.size(), 1u);
    expect_same_solid(read[0], in_float);
    EXPECT_EQ(read[0].name, "shape");  // the file's stem: binary headers carry no reliable name
  }
}

TEST_F(ShapeFiles, BinaryStlWhoseHeaderSaysSolid) {
  // Many binary writers start the header with "solid"; the size decides.
  write_binary_stl(file("tricky.stl"), cube(), "solid exported by some CAD program");
  const std::vector<ShapeMesh> read = read_shape_file(file("tricky.stl"));
  ASSERT_EQ(read.size(), 1u);
  expect_same_solid(read[0], cube());
}

TEST_F(ShapeFiles, ObjWithThreeObjectsGivesThreeShapes) {
  const std::vector<ShapeMesh> shapes = {cube(), translated(tetrahedron(), {3, 0, 0}), cylinder(6)};
  write_obj(file("three.obj"), shapes);
  const std::vector<ShapeMesh> read = read_shape_file(file("three.obj"));
  ASSERT_EQ(read.size(), 3u);
  EXPECT_EQ(read[0].name, "cube");
  EXPECT_EQ(read[1].name, "tetrahedron");
  EXPECT_EQ(read[2].name, "cylinder");
  EXPECT_EQ(read[1].vertices.size(), 4u);  // each shape has only its own vertices
  EXPECT_EQ(read[1].vertices[0].x, 3.0);
  for (std::size_t i = 0; i < 3; ++i) expect_same_solid(read[i], shapes[i]);
}

TEST_F(ShapeFiles, ObjPolygonsIndexFormsAndNegativeIndices) {
  // A unit cube as six quads, with texture and normal indices, negative indices, comments, a
  // continued line, groups, smoothing and materials (all ignored), and CRLF line ends.
  const fs::path path = write_text("quads.obj",
                                   "# cube\r\nmtllib cube.mtl\r\n"
                                   "v 0 0 0\r\nv +1 0 0\r\nv 1 1 0\r\nv 0 1 0\r\n"
                                   "v 0 0 1\r\nv 1 0 1\r\nv 1 1 1\r\nv 0 1 1 1.0\r\n"
                                   "vt 0 0\r\nvn 0 0 1\r\ng sides\r\ns off\r\nusemtl stone\r\n"
                                   "f 1/1 4/1 3/1 2/1\r\n"
                                   "f 5//1 6//1 7//1 8//1\r\n"
                                   "f 1/1/1 2/1/1 6/1/1 5/1/1\r\n"
                                   "f -6 -5 -1 \\\r\n -2\r\n"  // 3 4 8 7, continued
                                   "f 2 3 7 6\r\n"
                                   "f 4 1 5 8   # last\r\n");
  const std::vector<ShapeMesh> read = read_shape_file(path);
  ASSERT_EQ(read.size(), 1u);
  EXPECT_EQ(read[0].name, "quads");
  EXPECT_EQ(read[0].triangles.size(), 12u);
  EXPECT_NO_THROW(check_shape(read[0], read[0].origin));
  EXPECT_NEAR(shape_properties(read[0]).volume, 1.0, 1e-15);
}

TEST_F(ShapeFiles, DirectoryReadsObjAndStlSortedByName) {
  fs::create_directories(file("grains"));
  write_binary_stl(file("grains/b_cube.stl"), cube());
  write_obj(file("grains/a_two.obj"), std::vector<ShapeMesh>{tetrahedron(), cylinder(8)});
  write_ascii_stl(file("grains/C_tetra.STL"), std::vector<ShapeMesh>{tetrahedron()});
  write_text("grains/notes.txt", "not a shape");
  const std::vector<ShapeMesh> read = read_shape_file(file("grains"));
  ASSERT_EQ(read.size(), 4u);
  // Sorted by file name ("C_tetra.STL" < "a_two.obj" < "b_cube.stl" in byte order).
  EXPECT_EQ(read[0].origin, file("grains/C_tetra.STL").string() + ": shape 1");
  EXPECT_EQ(read[1].origin, file("grains/a_two.obj").string() + ": shape 1");
  EXPECT_EQ(read[2].origin, file("grains/a_two.obj").string() + ": shape 2");
  EXPECT_EQ(read[3].origin, file("grains/b_cube.stl").string() + ": shape 1");
  EXPECT_EQ(read[2].name, "cylinder");
  for (const ShapeMesh& s : read) EXPECT_NO_THROW(check_shape(s, s.origin));
}

// The message of the ShapeError that `f` throws ("" if it throws none).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const ShapeError& e) {
    return e.what();
  }
  return "";
}

#define EXPECT_MESSAGE(call, text) EXPECT_PRED_FORMAT2(::testing::IsSubstring, text, error_of([&] { call; }))

TEST_F(ShapeFiles, UnreadableFilesAreRefusedWithTheirReason) {
  const std::string missing = file("missing.obj").string();
  EXPECT_MESSAGE(read_shape_file(missing), missing + ": no such file or directory");
  EXPECT_MESSAGE(read_shape_file(write_text("empty.obj", "")), "empty.obj: empty file");
  EXPECT_MESSAGE(read_shape_file(write_text("empty.stl", "")), "empty.stl: empty file");
  EXPECT_MESSAGE(read_shape_file(write_text("points.obj", "v 0 0 0\nv 1 0 0\n")), "points.obj: no triangles");
  EXPECT_MESSAGE(read_shape_file(write_text("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n")),
                 "nan.obj: line 2: non-finite coordinate 'nan'");
  EXPECT_MESSAGE(read_shape_file(write_text("inf.obj", "v 0 0 0\nv 1 0 0\nv 0 -inf 0\nf 1 2 3\n")),
                 "inf.obj: line 3: non-finite coordinate '-inf'");
  EXPECT_MESSAGE(read_shape_file(write_text("text.obj", "v 0 0 0\nv 1 0 0\nv 0 1x 0\n")),
                 "text.obj: line 3: cannot read '1x' as a number");
  EXPECT_MESSAGE(read_shape_file(write_text("short.obj", "v 0 0\n")),
                 "short.obj: line 1: 'v' needs three coordinates");
  EXPECT_MESSAGE(read_shape_file(write_text("curve.obj", "v 0 0 0\ncurv 0 1 1 2\n")),
                 "curve.obj: line 2: unsupported OBJ statement 'curv'");
  const std::string four_vertices = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n";
  EXPECT_MESSAGE(read_shape_file(write_text("index.obj", four_vertices + "f 1 2 3\n\nf 1 2 9\n")),
                 "index.obj: line 7: vertex index 9 out of range (the file has 4 vertices)");
  EXPECT_MESSAGE(read_shape_file(write_text("zero.obj", four_vertices + "f 1 0 3\n")),
                 "zero.obj: line 5: vertex index 0 out of range");
  EXPECT_MESSAGE(read_shape_file(write_text("negative.obj", four_vertices + "f -1 -2 -5\n")),
                 "negative.obj: line 5: vertex index -5 out of range (4 vertices so far)");
  EXPECT_MESSAGE(read_shape_file(write_text("face.obj", four_vertices + "f 1 2\n")),
                 "face.obj: line 5: a face needs at least three vertices");
  EXPECT_MESSAGE(read_shape_file(write_text("slash.obj", four_vertices + "f 1 2 x/1\n")),
                 "slash.obj: line 5: cannot read 'x/1' as a vertex index");
  EXPECT_MESSAGE(read_shape_file(write_text("loop.stl", "solid s\nfacet normal 0 0 1\nvertex 0 0 0\n")),
                 "loop.stl: line 3: 'vertex' outside a loop");
  EXPECT_MESSAGE(read_shape_file(write_text("open.stl", "solid s\n")),
                 "open.stl: line 1: file ends inside a solid");
  EXPECT_MESSAGE(read_shape_file(write_text("hollow.stl", "solid s\nendsolid s\n")),
                 "hollow.stl: shape 1: no triangles (solid at line 1 is empty)");
  EXPECT_MESSAGE(read_shape_file(write_text("shape.ply", "ply\n")),
                 "shape.ply: unknown shape file type '.ply'");
  fs::create_directories(file("nothing"));
  EXPECT_MESSAGE(read_shape_file(file("nothing")), "no .obj or .stl files in the directory");
}

TEST_F(ShapeFiles, BinaryStlSizeAndCountAreCheckedBeforeReading) {
  // Ten million triangles: a sparse file of the right size (84 + 50e7 bytes) takes no disk, and
  // must be refused from its header alone, at once.
  constexpr std::uint32_t kTriangles = 10'000'000;
  {
    std::string header(80, ' ');
    for (int k = 0; k < 4; ++k) header += static_cast<char>((kTriangles >> (8 * k)) & 0xFF);
    std::ofstream(file("huge.stl"), std::ios::binary) << header;
  }
  fs::resize_file(file("huge.stl"), 84 + 50ull * kTriangles);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_MESSAGE(read_shape_file(file("huge.stl")),
                 "huge.stl: 10000000 triangles, more than the limit of 2000000 for a shape file");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 0.5);

  // A truncated binary STL (the header promises more records than the file has).
  write_binary_stl(file("cut.stl"), cube());
  fs::resize_file(file("cut.stl"), 84 + 50 * 11);
  EXPECT_MESSAGE(
      read_shape_file(file("cut.stl")),
      "cut.stl: not an ASCII STL, and as a binary STL its header's 12 triangles need 684 bytes but "
      "the file has 634");

  ShapeMesh poisoned = cube();
  poisoned.vertices[2].y = NAN;
  write_binary_stl(file("nan.stl"), poisoned);
  EXPECT_MESSAGE(read_shape_file(file("nan.stl")), "nan.stl: triangle 1: non-finite coordinate");
}

TEST_F(ShapeFiles, RepeatedVerticesAreWeldedAndCollapsedTrianglesDropped) {
  // A tetrahedron whose corner 1 is written twice, plus a face with a repeated vertex (an
  // exporter's artefact): one shape of 4 vertices and 4 triangles.
  const fs::path path = write_text("dup.obj",
                                   "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1 0 0\n"
                                   "f 1 3 2\nf 1 5 4\nf 1 4 3\nf 2 3 4\nf 1 1 2\n");
  const std::vector<ShapeMesh> read = read_shape_file(path);
  ASSERT_EQ(read.size(), 1u);
  EXPECT_EQ(read[0].vertices.size(), 4u);
  EXPECT_EQ(read[0].triangles.size(), 4u);
  EXPECT_NO_THROW(check_shape(read[0], "dup"));
}

// ---- check_shape --------------------------------------------------------------------------------

TEST(CheckShape, AcceptsClosedSolids) {
  for (const ShapeMesh& m : {cube(), tetrahedron(), cylinder(3), cylinder(64), l_prism(), icosphere_shape(0),
                             icosphere_shape(3), ellipsoid_shape(2, {1, 0.2, 0.1})})
    EXPECT_NO_THROW(check_shape(m, m.name)) << m.name;
}

TEST(CheckShape, EachProblemHasItsMessage) {
  ShapeMesh open = cube();
  open.triangles.pop_back();
  EXPECT_MESSAGE(check_shape(open, "f.obj: shape 3"), "f.obj: shape 3: not closed (3 boundary edges)");

  ShapeMesh flipped_one = cube();
  std::swap(flipped_one.triangles[0].v[1], flipped_one.triangles[0].v[2]);
  EXPECT_MESSAGE(check_shape(flipped_one, "s"),
                 "s: inconsistently oriented (3 edges run the same way in both triangles)");

  ShapeMesh inverted = cube();
  for (Triangle& t : inverted.triangles) std::swap(t.v[1], t.v[2]);
  EXPECT_MESSAGE(check_shape(inverted, "s"), "s: inverted (volume -1): faces point inward");

  // Cubes sharing an edge: four triangles on it.
  const ShapeMesh edge_pair = welded(combined(cube(), translated(cube(), {1, 1, 0})));
  EXPECT_MESSAGE(check_shape(edge_pair, "s"), "s: not 2-manifold (1 edge shared by more than two triangles)");

  // Cubes sharing a corner: every edge fine, but two fans meet at the vertex.
  const ShapeMesh corner_pair = welded(combined(cube(), translated(cube(), {1, 1, 1})));
  EXPECT_MESSAGE(check_shape(corner_pair, "s"),
                 "s: not 2-manifold at 1 vertex (separate fans of triangles meet there");

  const ShapeMesh overlapping = combined(cube(), translated(cube(), {0.5, 0.3, 0.2}));
  EXPECT_MESSAGE(check_shape(overlapping, "s"), "s: self-intersecting (");

  const ShapeMesh apart = combined(cube(), translated(cube(), {2, 0, 0}));
  EXPECT_MESSAGE(check_shape(apart, "s"), "s: 2 connected components (a grain must be one piece)");

  // A tetrahedron whose face 0-2-1 is split at a point on its edge 0-1: the triangle (0, m, 1)
  // then has collinear corners.
  ShapeMesh sliver = tetrahedron();
  sliver.vertices.push_back({0.5, 0, 0});  // vertex 4, on edge 0-1
  sliver.triangles[0] = {{0, 2, 4}};
  sliver.triangles.push_back({{4, 2, 1}});
  sliver.triangles.push_back({{0, 4, 1}});  // closes the split edge: zero area
  EXPECT_MESSAGE(check_shape(sliver, "s"), "s: 1 degenerate triangle (zero area, e.g. triangle 6)");

  ShapeMesh stray = cube();
  stray.vertices.push_back({5, 5, 5});
  EXPECT_MESSAGE(check_shape(stray, "s"), "s: 1 vertex used by no triangle");

  ShapeMesh bad_index = cube();
  bad_index.triangles[4].v[1] = 8;
  EXPECT_MESSAGE(check_shape(bad_index, "s"), "s: triangle 5 uses vertex 9 of 8");

  ShapeMesh poisoned = cube();
  poisoned.vertices[3].z = INFINITY;
  EXPECT_MESSAGE(check_shape(poisoned, "s"), "s: vertex 4 has a non-finite coordinate");

  EXPECT_MESSAGE(check_shape(ShapeMesh{}, "s"), "s: no triangles");
}

TEST(CheckShape, FoldedSurfaceIsSelfIntersecting) {
  // One vertex of a level-2 icosphere pushed through the centre to the far side: its fan of
  // triangles pierces the opposite surface, with the topology (closed, oriented) intact.
  ShapeMesh folded = icosphere_shape(2);
  folded.vertices[0] = -1.3 * folded.vertices[0];
  EXPECT_MESSAGE(check_shape(folded, "s"), "s: self-intersecting (");

  // Two corners of a cube's top pulled down through its bottom: the tilted top cuts the bottom.
  ShapeMesh sunk = cube();
  for (std::uint32_t v : {4u, 5u}) sunk.vertices[v].z = -0.5;
  EXPECT_MESSAGE(check_shape(sunk, "s"), "s: self-intersecting (");

  // A tetrahedron with its apex pulled into the base plane and past it: coplanar folds.
  ShapeMesh flat = tetrahedron();
  flat.vertices[3] = {0.6, 0.6, 0.0};  // outside the base triangle, in its plane
  EXPECT_MESSAGE(check_shape(flat, "s"), "s: self-intersecting (");
}

// Two tetrahedra at random poses in one shape: their surfaces cross exactly when an edge of one
// pierces a face of the other (general position). check_shape must agree with that reference,
// computed here from signs of determinants only.
TEST(CheckShape, SelfIntersectionAgreesWithEdgeFaceReference) {
  auto orient = [](Vec3 a, Vec3 b, Vec3 c, Vec3 d) { return kern::dot(kern::cross(b - a, c - a), d - a); };
  auto edge_pierces = [&](Vec3 p, Vec3 q, Vec3 a, Vec3 b, Vec3 c) {
    if ((orient(a, b, c, p) > 0) == (orient(a, b, c, q) > 0)) return false;
    const double s1 = orient(p, q, a, b), s2 = orient(p, q, b, c), s3 = orient(p, q, c, a);
    return (s1 > 0 && s2 > 0 && s3 > 0) || (s1 < 0 && s2 < 0 && s3 < 0);
  };
  Rng rng(7);
  int crossing = 0;
  for (int trial = 0; trial < 400; ++trial) {
    ShapeMesh a = tetrahedron(), b = tetrahedron();
    for (Vec3& v : a.vertices) v = {rng.uniform(0, 1), rng.uniform(0, 1), rng.uniform(0, 1)};
    for (Vec3& v : b.vertices) v = {rng.uniform(0.4, 1.4), rng.uniform(0, 1), rng.uniform(0, 1)};
    for (ShapeMesh* m : {&a, &b})
      if (shape_properties(*m).volume < 0)
        for (Triangle& t : m->triangles) std::swap(t.v[1], t.v[2]);
    bool reference = false;
    for (const ShapeMesh* edges : {&a, &b}) {
      const ShapeMesh* faces = edges == &a ? &b : &a;
      for (int i = 0; i < 4; ++i)
        for (int j = i + 1; j < 4; ++j)
          for (const Triangle& t : faces->triangles)
            reference |= edge_pierces(edges->vertices[i], edges->vertices[j], faces->vertices[t.v[0]],
                                      faces->vertices[t.v[1]], faces->vertices[t.v[2]]);
    }
    crossing += reference;
    const std::string message = error_of([&] { check_shape(combined(a, b), "pair"); });
    // Not crossing: disjoint or nested, both refused as two components.
    EXPECT_EQ(message.find("self-intersecting") != std::string::npos, reference) << trial << ": " << message;
  }
  EXPECT_GT(crossing, 100);  // both outcomes well represented
  EXPECT_LT(crossing, 300);
}

TEST(CheckShape, HundredThousandTrianglesWellUnderASecond) {
  const ShapeMesh sphere = cube_sphere(92);
  ASSERT_EQ(sphere.triangles.size(), 101'568u);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_NO_THROW(check_shape(sphere, "cube sphere"));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("[ measured ] check_shape on %zu triangles: %.3f s\n", sphere.triangles.size(), seconds);
  EXPECT_LT(seconds, 1.0);
  // And it still finds one bad pair among them: a vertex pushed through the far side.
  ShapeMesh dented = sphere;
  dented.vertices[12345] = -1.01 * dented.vertices[12345];
  EXPECT_MESSAGE(check_shape(dented, "s"), "s: self-intersecting (");
}

// ---- convex hull --------------------------------------------------------------------------------

// Qhull's own volume of the points' hull (as engine/analysis/grain_shape.cpp gets it).
double qhull_volume(std::span<const Vec3> points) {
  std::vector<double> xyz;
  for (const Vec3& p : points) xyz.insert(xyz.end(), {p.x, p.y, p.z});
  qhT qh_state;
  qhT* qh = &qh_state;
  QHULL_LIB_CHECK
  qh_zero(qh, stderr);
  char options[] = "qhull Qt";
  const int exit_code =
      qh_new_qhull(qh, 3, static_cast<int>(points.size()), xyz.data(), False, options, nullptr, stderr);
  double volume = NAN;
  if (exit_code == 0) {
    qh_getarea(qh, qh->facet_list);
    volume = qh->totvol;
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0, totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
  return volume;
}

TEST(ConvexHull, RandomPointsMatchBruteForce) {
  Rng rng(42);
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<Vec3> points(40);
    for (Vec3& p : points) p = {rng.uniform(-1, 1), rng.uniform(-0.5, 0.5), rng.uniform(0, 2)};
    const ShapeMesh hull = convex_hull(points, "random");
    EXPECT_NO_THROW(check_shape(hull, "hull"));
    // Brute force: a triple is a hull face when all other points lie on one side of its plane.
    std::set<std::array<std::size_t, 3>> faces;
    std::set<std::size_t> corners;
    double brute_six_volume = 0.0;
    const std::size_t n = points.size();
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j)
        for (std::size_t k = j + 1; k < n; ++k) {
          const Vec3 normal = kern::cross(points[j] - points[i], points[k] - points[i]);
          int above = 0, below = 0;
          for (std::size_t m = 0; m < n; ++m) {
            if (m == i || m == j || m == k) continue;  // on the plane up to rounding
            const double d = kern::dot(normal, points[m] - points[i]);
            above += d > 0;
            below += d < 0;
          }
          if (above > 0 && below > 0) continue;
          faces.insert({i, j, k});
          corners.insert({i, j, k});
          const double w = kern::dot(points[i], kern::cross(points[j], points[k]));
          brute_six_volume += above == 0 ? w : -w;  // oriented outward
        }
    EXPECT_EQ(hull.triangles.size(), faces.size());
    EXPECT_EQ(hull.vertices.size(), corners.size());
    // Hull vertices are exactly the brute-force corners, in input order.
    std::vector<std::size_t> expected(corners.begin(), corners.end());
    for (std::size_t v = 0; v < hull.vertices.size() && v < expected.size(); ++v) {
      EXPECT_EQ(hull.vertices[v].x, points[expected[v]].x);
      EXPECT_EQ(hull.vertices[v].z, points[expected[v]].z);
    }
    // Every input point inside or on every face plane.
    for (const Triangle& t : hull.triangles) {
      const Vec3 a = hull.vertices[t.v[0]];
      const Vec3 normal = kern::normalized(kern::cross(hull.vertices[t.v[1]] - a, hull.vertices[t.v[2]] - a));
      for (const Vec3& p : points) EXPECT_LE(kern::dot(normal, p - a), 1e-12);
    }
    const double volume = shape_properties(hull).volume;
    EXPECT_NEAR(volume, brute_six_volume / 6.0, 1e-12 * volume);
    EXPECT_NEAR(volume, qhull_volume(points), 1e-12 * volume);
  }
}

TEST(ConvexHull, KeepsAllPointsOfASphereAndDropsInnerOnes) {
  const Icosphere ico = make_icosphere(3);
  std::vector<Vec3> points = ico.vertices;
  for (int k = 0; k < 50; ++k) points.push_back(0.01 * k * ico.vertices[k]);  // inside
  points.push_back(ico.vertices[7]);                                          // a duplicate
  const ShapeMesh hull = convex_hull(points, "sphere");
  EXPECT_EQ(hull.vertices.size(), ico.vertices.size());
  EXPECT_EQ(hull.triangles.size(), ico.topology.triangles.size());
  EXPECT_NO_THROW(check_shape(hull, "hull"));
  EXPECT_TRUE(is_convex(hull, 1e-12));
  // The icosphere is its own hull: same volume.
  const double volume = shape_properties(icosphere_shape(3)).volume;
  EXPECT_NEAR(shape_properties(hull).volume, volume, 1e-12 * volume);
}

TEST(ConvexHull, CoplanarAndCollinearPointsAreNotVertices) {
  // A cube's corners, edge midpoints, face centres and a grid on its faces: only the 8 corners
  // are hull vertices, and the triangulated square faces are valid triangles.
  std::vector<Vec3> points;
  for (int i = 0; i <= 4; ++i)
    for (int j = 0; j <= 4; ++j)
      for (int k = 0; k <= 4; ++k)
        if (i % 4 == 0 || j % 4 == 0 || k % 4 == 0) points.push_back({0.25 * i, 0.25 * j, 0.25 * k});
  const ShapeMesh hull = convex_hull(points, "cube");
  EXPECT_EQ(hull.vertices.size(), 8u);
  EXPECT_EQ(hull.triangles.size(), 12u);
  EXPECT_NO_THROW(check_shape(hull, "cube hull"));
  EXPECT_NEAR(shape_properties(hull).volume, 1.0, 1e-15);
}

// Mean bounding-box diagonal of runs of 16 consecutive triangles (the engine's patches).
double mean_patch_diagonal(const ShapeMesh& m) {
  double sum = 0.0;
  std::size_t patches = 0;
  for (std::size_t first = 0; first < m.triangles.size(); first += 16, ++patches) {
    Aabb box;
    for (std::size_t t = first; t < std::min(first + 16, m.triangles.size()); ++t)
      for (std::uint32_t v : m.triangles[t].v) box.grow(m.vertices[v]);
    sum += kern::norm(box.hi - box.lo);
  }
  return sum / static_cast<double>(patches);
}

TEST(ConvexHull, TrianglesComeInCompactPatches) {
  for (int level : {2, 4}) {
    const ShapeMesh sphere = icosphere_shape(level);
    // Qhull's own order, for comparison, is what the hull would have without sorting: simulate
    // an unordered hull by shuffling the sorted one.
    const ShapeMesh hull = convex_hull(sphere.vertices, "sphere");
    ShapeMesh shuffled = hull;
    Rng rng(3);
    for (std::size_t i = shuffled.triangles.size(); i > 1; --i)
      std::swap(shuffled.triangles[i - 1], shuffled.triangles[rng.bits() % i]);
    const double ours = mean_patch_diagonal(hull), icosphere = mean_patch_diagonal(sphere),
                 random = mean_patch_diagonal(shuffled);
    std::printf("[ measured ] level %d patch diagonal: hull %.4f, icosphere %.4f, shuffled %.4f\n", level,
                ours, icosphere, random);
    EXPECT_LT(ours, 1.35 * icosphere);
    EXPECT_LT(ours, 0.5 * random);
  }
  // An elongated shape too (directions are taken in the box-normalised frame).
  const ShapeMesh needle = convex_hull(ellipsoid_shape(4, {1, 0.2, 0.1}).vertices, "needle");
  EXPECT_LT(mean_patch_diagonal(needle), 1.35 * mean_patch_diagonal(ellipsoid_shape(4, {1, 0.2, 0.1})));
}

TEST(ConvexHull, DegenerateInputIsRefused) {
  const std::vector<Vec3> three = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_MESSAGE(convex_hull(three, "g"), "g: convex hull of 3 points (needs at least 4)");
  std::vector<Vec3> flat;
  for (int i = 0; i < 10; ++i) flat.push_back({std::cos(i), std::sin(i), 0.0});
  EXPECT_MESSAGE(convex_hull(flat, "g"), "g: the points span no volume");
  std::vector<Vec3> line;
  for (int i = 0; i < 10; ++i) line.push_back({1.0 * i, 2.0 * i, 3.0 * i});
  EXPECT_MESSAGE(convex_hull(line, "g"), "g: the points span no volume");
  std::vector<Vec3> poisoned = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, NAN}};
  EXPECT_MESSAGE(convex_hull(poisoned, "g"), "g: convex hull of a non-finite point");
}

TEST(ConvexHull, IsConvexTellsConvexFromNot) {
  EXPECT_TRUE(is_convex(cube(), 1e-12));
  EXPECT_TRUE(is_convex(ellipsoid_shape(3, {1, 0.7, 0.4}), 1e-12));
  EXPECT_TRUE(is_convex(cylinder(32), 1e-12));
  EXPECT_FALSE(is_convex(l_prism(), 1e-3));
  ShapeMesh dimpled = icosphere_shape(2);
  dimpled.vertices[0] = 0.8 * dimpled.vertices[0];
  EXPECT_FALSE(is_convex(dimpled, 1e-3));
  EXPECT_TRUE(is_convex(convex_hull(dimpled.vertices, "hull"), 1e-12));
}

TEST(ConvexHull, DecimationBoundAndLoss) {
  const ShapeMesh dense = icosphere_shape(5);  // 20 480 triangles
  const MeshProperties before = shape_properties(dense);
  for (std::size_t target : {2000u, 500u, 100u}) {
    const ShapeMesh coarse = decimate_to(dense, target);
    ASSERT_LE(coarse.triangles.size(), target);
    EXPECT_GE(coarse.triangles.size(), target * 7 / 10) << "the bisection should get close to the target";
    EXPECT_NO_THROW(check_shape(coarse, "decimated"));
    EXPECT_TRUE(is_convex(coarse, 1e-12));
    const MeshProperties after = shape_properties(coarse);
    const double volume_loss = 1.0 - after.volume / before.volume, area_loss = 1.0 - after.area / before.area;
    std::printf("[ measured ] level-5 icosphere -> %zu triangles: volume -%.3f %%, area -%.3f %%\n",
                coarse.triangles.size(), 100 * volume_loss, 100 * area_loss);
    // Inscribed: never grows.
    EXPECT_GE(volume_loss, 0.0);
    EXPECT_GE(area_loss, 0.0);
    const double bound = target == 2000u ? 0.015 : target == 500u ? 0.05 : 0.25;
    EXPECT_LT(volume_loss, bound);
    EXPECT_LT(area_loss, bound / 2);
    // The extents survive exactly (the extreme vertices along each axis are always kept).
    Aabb box;
    for (const Vec3& v : coarse.vertices) box.grow(v);
    EXPECT_EQ(box.lo.x, -1.0);
    EXPECT_EQ(box.hi.x, 1.0);
    EXPECT_EQ(box.hi.y - box.lo.y, 2.0);
    EXPECT_EQ(box.hi.z - box.lo.z, 2.0);
  }
  // An elongated dense scan.
  const ShapeMesh rice = ellipsoid_shape(5, {1.0, 0.4, 0.3});
  const ShapeMesh small = decimate_to(rice, 300);
  EXPECT_LE(small.triangles.size(), 300u);
  EXPECT_NO_THROW(check_shape(small, "rice"));
  const double rice_loss = 1.0 - shape_properties(small).volume / shape_properties(rice).volume;
  std::printf("[ measured ] ellipsoid 1 : 0.4 : 0.3, level 5 -> %zu triangles: volume -%.3f %%\n",
              small.triangles.size(), 100 * rice_loss);
  EXPECT_LT(rice_loss, 0.1);
  // Already small enough: unchanged.
  EXPECT_EQ(decimate_to(cube(), 12).triangles.size(), 12u);
}

// ---- families -----------------------------------------------------------------------------------

TEST(Families, EllipsoidVolumeConverges) {
  const std::array<double, 3> ratios = {2.0, 1.5, 1.0};  // unit size: semi-axes 1, 0.75, 0.5
  const double exact = 4.0 / 3.0 * kPi * 1.0 * 0.75 * 0.5;
  double previous_error = 1.0;
  for (int level = 0; level <= 5; ++level) {
    const ShapeMesh e = ellipsoid_shape(level, ratios);
    EXPECT_EQ(e.triangles.size(), 20u << (2 * level));
    EXPECT_NO_THROW(check_shape(e, "ellipsoid"));
    const double error = 1.0 - shape_properties(e).volume / exact;
    EXPECT_GT(error, 0.0);  // inscribed
    EXPECT_LT(error, previous_error);
    previous_error = error;
    if (level == 4) {
      EXPECT_LT(error, 0.005);
    }
  }
  Aabb box;
  for (const Vec3& v : ellipsoid_shape(3, ratios).vertices) box.grow(v);
  EXPECT_DOUBLE_EQ(box.hi.x, 1.0);  // largest semi-axis 1, centred
  EXPECT_DOUBLE_EQ(box.lo.x, -1.0);
}

TEST(Families, SuperellipsoidAtTwoIsTheEllipsoid) {
  const std::array<double, 3> ratios = {1.0, 0.8, 0.6};
  const ShapeMesh e = ellipsoid_shape(3, ratios), s = superellipsoid_shape(3, ratios, 2.0);
  ASSERT_EQ(s.vertices.size(), e.vertices.size());
  ASSERT_EQ(s.triangles.size(), e.triangles.size());
  for (std::size_t v = 0; v < e.vertices.size(); ++v)
    EXPECT_LT(kern::norm(s.vertices[v] - e.vertices[v]), 1e-15);
  for (std::size_t t = 0; t < e.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(s.triangles[t].v[k], e.triangles[t].v[k]);
}

TEST(Families, SuperellipsoidVolumeRisesTowardTheBox) {
  const std::array<double, 3> ratios = {1.0, 0.8, 0.6};
  const double box = 8.0 * 1.0 * 0.8 * 0.6;
  double previous = 0.0;
  for (double p : {1.0, 1.5, 2.0, 3.0, 4.0, 8.0, 20.0, 100.0}) {
    const ShapeMesh s = superellipsoid_shape(4, ratios, p);
    const double volume = shape_properties(s).volume;
    EXPECT_GT(volume, previous) << p;
    EXPECT_LT(volume, box);
    previous = volume;
    EXPECT_NO_THROW(check_shape(s, "superellipsoid"));
    EXPECT_TRUE(is_convex(s, 1e-9)) << p;
    // Convex by flips: the icosphere's vertices and triangle count are kept.
    EXPECT_EQ(s.vertices.size(), 2562u) << p;
    EXPECT_EQ(s.triangles.size(), 5120u) << p;
  }
  EXPECT_GT(previous / box, 0.99);
  EXPECT_NEAR(shape_properties(superellipsoid_shape(4, ratios, 1.0)).volume, 8.0 * 0.8 * 0.6 / 6.0,
              1e-12);  // octahedron
  EXPECT_THROW(superellipsoid_shape(2, ratios, 0.5), std::invalid_argument);
  EXPECT_THROW(ellipsoid_shape(6, ratios), std::invalid_argument);
  EXPECT_THROW(ellipsoid_shape(2, {1.0, 0.0, 1.0}), std::invalid_argument);
}

TEST(Families, EveryFamilyMeshIsAValidConvexSolid) {
  for (int level = 0; level <= 4; ++level) {
    for (const auto& ratios : {std::array{1.0, 1.0, 1.0}, std::array{1.0, 0.5, 0.2}}) {
      EXPECT_NO_THROW(check_shape(ellipsoid_shape(level, ratios), "ellipsoid"));
      for (double p : {1.0, 3.0, 10.0}) {
        const ShapeMesh s = superellipsoid_shape(level, ratios, p);
        EXPECT_NO_THROW(check_shape(s, "superellipsoid"));
        EXPECT_TRUE(is_convex(s, 1e-9));
      }
    }
    for (double roundness : {0.0, 0.5, 1.0}) {
      const ShapeMesh g = sand_grain_shape(level, 0.6, roundness, 11);
      EXPECT_NO_THROW(check_shape(g, "sand grain"));
      EXPECT_TRUE(is_convex(g, 1e-9));
    }
  }
}

double wadell_sphericity(const ShapeMesh& m) {
  const MeshProperties p = shape_properties(m);
  return std::cbrt(kPi) * std::pow(6.0 * p.volume, 2.0 / 3.0) / p.area;
}

// Share of the surface's turning (edge length x dihedral turn) at edges turning more than 20
// degrees: 1 for a polyhedron's creases, 0 for a finely meshed smooth body.
double sharp_edge_share(const ShapeMesh& m) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, Vec3> first_normal;
  double sharp = 0.0, total = 0.0;
  for (const Triangle& t : m.triangles) {
    const Vec3 a = m.vertices[t.v[0]];
    const Vec3 n = kern::normalized(kern::cross(m.vertices[t.v[1]] - a, m.vertices[t.v[2]] - a));
    for (int k = 0; k < 3; ++k) {
      const auto [lo, hi] = std::minmax(t.v[k], t.v[(k + 1) % 3]);
      const auto [it, inserted] = first_normal.emplace(std::pair{lo, hi}, n);
      if (inserted) continue;
      const double turn = std::acos(std::clamp(kern::dot(n, it->second), -1.0, 1.0));
      const double weighted = kern::norm(m.vertices[lo] - m.vertices[hi]) * turn;
      total += weighted;
      if (turn > 20.0 * kPi / 180.0) sharp += weighted;
    }
  }
  return sharp / total;
}

TEST(Families, SandGrainsAreDeterministic) {
  const ShapeMesh a = sand_grain_shape(3, 0.7, 0.4, 123), b = sand_grain_shape(3, 0.7, 0.4, 123);
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  for (std::size_t v = 0; v < a.vertices.size(); ++v) {
    EXPECT_EQ(a.vertices[v].x, b.vertices[v].x);
    EXPECT_EQ(a.vertices[v].y, b.vertices[v].y);
    EXPECT_EQ(a.vertices[v].z, b.vertices[v].z);
  }
  for (std::size_t t = 0; t < a.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(a.triangles[t].v[k], b.triangles[t].v[k]);
  const ShapeMesh c = sand_grain_shape(3, 0.7, 0.4, 124);
  EXPECT_NE(shape_properties(a).volume, shape_properties(c).volume);
  // Centred on its centroid.
  const Vec3 centroid = shape_properties(a).centroid;
  EXPECT_LT(kern::norm(centroid), 1e-12);
  // Roundness 0 is the angular polyhedron itself: the corners and nothing else.
  const ShapeMesh angular = sand_grain_shape(3, 0.7, 0.0, 123);
  EXPECT_EQ(angular.vertices.size(), static_cast<std::size_t>(kSandGrainCorners));
  EXPECT_THROW(sand_grain_shape(3, 0.0, 0.5, 1), std::invalid_argument);
  EXPECT_THROW(sand_grain_shape(3, 0.5, 1.5, 1), std::invalid_argument);
}

TEST(Families, SandGrainSphericityRisesWithItsParameter) {
  for (std::uint64_t seed = 1; seed <= 5; ++seed)
    for (double roundness : {0.0, 0.5, 1.0}) {
      double previous = 0.0;
      std::string row;
      for (double s : {0.3, 0.5, 0.7, 1.0}) {
        const double psi = wadell_sphericity(sand_grain_shape(3, s, roundness, seed));
        EXPECT_GT(psi, previous) << "seed " << seed << " roundness " << roundness << " s " << s;
        previous = psi;
        char cell[32];
        std::snprintf(cell, sizeof cell, " s=%.1f:%.3f", s, psi);
        row += cell;
      }
      if (seed == 1)
        std::printf("[ measured ] sand grain, roundness %.1f, Wadell sphericity%s\n", roundness, row.c_str());
    }
}

TEST(Families, SandGrainRoundnessSmoothsMonotonically) {
  for (std::uint64_t seed = 1; seed <= 5; ++seed)
    for (double s : {0.6, 1.0}) {
      const double ellipsoid_volume = 4.0 / 3.0 * kPi * std::sqrt(s) * s;
      double previous_fill = 0.0, previous_sharp = 2.0;
      std::string row;
      for (double roundness : {0.0, 0.25, 0.5, 0.75, 1.0}) {
        const ShapeMesh g = sand_grain_shape(4, s, roundness, seed);
        // The blend moves every point outward, so the hull (hence the volume) can only grow...
        const double fill = shape_properties(g).volume / ellipsoid_volume;
        EXPECT_GT(fill, previous_fill);
        // ...and the turning moves from sharp creases to a smooth spread.
        const double sharp = sharp_edge_share(g);
        EXPECT_LT(sharp, previous_sharp + 1e-12)
            << "seed " << seed << " s " << s << " roundness " << roundness;
        previous_fill = fill;
        previous_sharp = sharp;
        char cell[48];
        std::snprintf(cell, sizeof cell, " r=%.2f:%.3f/%.3f", roundness, fill, sharp);
        row += cell;
      }
      EXPECT_GT(previous_fill, 0.99);   // roundness 1 is the ellipsoid
      EXPECT_LT(previous_sharp, 0.01);  // with no sharp edge at level 4
      if (seed == 1)
        std::printf("[ measured ] sand grain s=%.1f, volume / ellipsoid and sharp-edge share:%s\n", s,
                    row.c_str());
    }
}

}  // namespace
}  // namespace s3d

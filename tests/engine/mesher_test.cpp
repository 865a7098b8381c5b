// Tetrahedral mesh of a pack (paper section 13): grains touching in a point, on a face or in a
// settled pack are cleaned up and meshed; every tetrahedron read back from pack.node / pack.ele
// has a positive volume, each grain's region adds up to its cleaned surface's volume within
// 1e-6 and the pore region to the rest of the box.
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "contact_cleanup.h"
#include "icosphere.h"
#include "topology.h"
#include "tetgen_log.h"
#include "window_clip.h"
#include "morphology.h"
#include "rng.h"
#include "settle3d/errors.h"
#include "settle3d/mesh.h"
#include "settle3d/analysis.h"
#include "settle3d/simulation.h"

namespace s3d {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("settle3d_mesher_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  return dir;
}

// A grain for a hand-made pack: vertices in world coordinates, properties from the mesh.
void add_grain(Pack& pack, const Topology& topology, const std::vector<Vec3>& vertices, double sieve) {
  if (pack.shapes.empty()) {
    PackShape& shape = pack.shapes.emplace_back();
    shape.vertex_count = topology.vertex_count;
    for (const Triangle& t : topology.triangles) shape.triangles.push_back({t.v[0], t.v[1], t.v[2]});
  }
  const MeshProperties p = compute_properties(vertices, topology);
  PackGrain g;
  g.first_vertex = pack.vertices.size() / 3;
  g.sieve_diameter = sieve;
  g.volume = p.volume;
  g.area = p.area;
  g.cg = {p.centroid.x, p.centroid.y, p.centroid.z};
  for (const Vec3& v : vertices) {
    g.bounding_radius = std::max(g.bounding_radius, kern::norm(v - p.centroid));
    pack.vertices.insert(pack.vertices.end(), {v.x, v.y, v.z});
  }
  pack.grains.push_back(g);
}

std::vector<Vec3> posed(const std::vector<Vec3>& vertices, const Eigen::Quaterniond& q, Vec3 shift) {
  const Rotation r = Rotation::from_quaternion(q);
  std::vector<Vec3> out;
  for (const Vec3& v : vertices) out.push_back(r.apply(v) + shift);
  return out;
}

// Two regular icosahedra (circumradius 0.2 mm): B at the origin, A turned so that one of its
// vertices points at the centre of one of B's faces and moved so that it lies there (exactly up
// to rounding) plus `gap` along the face's normal.
Pack two_icosahedra(double gap) {
  const Icosphere ico = make_icosphere(0);
  std::vector<Vec3> unit;
  for (const Vec3& v : ico.vertices) unit.push_back(0.2 * v);
  Pack pack;
  add_grain(pack, ico.topology, unit, 0.4);
  const Triangle& f = ico.topology.triangles[0];
  const Vec3 centre = (1.0 / 3.0) * (unit[f.v[0]] + unit[f.v[1]] + unit[f.v[2]]);
  const Vec3 n = kern::normalized(kern::cross(unit[f.v[1]] - unit[f.v[0]], unit[f.v[2]] - unit[f.v[0]]));
  const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(to_eigen(unit[3]), to_eigen(-1.0 * n));
  const Vec3 apex = Rotation::from_quaternion(q).apply(unit[3]);
  add_grain(pack, ico.topology, posed(unit, q, centre + gap * n - apex), 0.4);
  return pack;
}

// Two regular icosahedra touching edge on edge: B at the origin; A is B turned half round an
// axis across one of B's edge midpoints m, a quarter round the direction of m, and moved by 2 m.
// Both edges lie in the plane through m normal to it (a supporting plane of both), crossing at m.
Pack icosahedra_edge_on_edge() {
  const Icosphere ico = make_icosphere(0);
  std::vector<Vec3> unit;
  for (const Vec3& v : ico.vertices) unit.push_back(0.2 * v);
  Pack pack;
  add_grain(pack, ico.topology, unit, 0.4);
  const Edge& e = ico.topology.edges[0];
  const Vec3 m = 0.5 * (unit[e.v[0]] + unit[e.v[1]]);
  const Eigen::Vector3d n = to_eigen(m).normalized();
  const Eigen::Vector3d across = to_eigen(unit[e.v[1]] - unit[e.v[0]]).normalized();
  const Eigen::Quaterniond q = Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * M_PI, n)) *
                               Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, across));
  add_grain(pack, ico.topology, posed(unit, q, 2.0 * m), 0.4);
  return pack;
}

// Two flat mica plates (refinement 1, sieve diameter 0.4 mm) lying on each other face on face:
// the upper one turned by 0.3 rad about the plates' normal and shifted, so that their flat faces
// overlap with different triangulations.
Pack two_mica_plates() {
  const Icosphere ico = make_icosphere(1);
  const Morphology m = morphology_preset("mica");
  const ShapeTemplate shape = make_shape_template(ico, m);
  Rng rng(1);
  const GrainPrototype proto = make_prototype(shape, ico.topology, m, 0.4, rng);
  double top = -1.0;
  for (const Vec3& v : proto.vertices) top = std::max(top, v.z);  // the flat face, z = top
  Pack pack;
  add_grain(pack, ico.topology, proto.vertices, proto.sieve_diameter);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  add_grain(pack, ico.topology, posed(proto.vertices, q, {0.05, 0.03, 2.0 * top}), proto.sieve_diameter);
  return pack;
}

struct ReadMesh {
  std::vector<std::array<double, 3>> nodes;
  std::vector<std::array<std::size_t, 4>> tets;
  std::vector<int> region;
};

// Reads pack.node and pack.ele back (TetGen formats, '#' comments, numbered from 1).
ReadMesh read_mesh(const fs::path& dir) {
  auto lines = [](const fs::path& path) {
    std::ifstream in(path);
    EXPECT_TRUE(in.good()) << path;
    std::vector<std::string> out;
    for (std::string line; std::getline(in, line);)
      if (!line.empty() && line[0] != '#') out.push_back(line);
    return out;
  };
  ReadMesh mesh;
  const auto node_lines = lines(dir / "pack.node");
  std::size_t count = 0, dim = 0;
  std::istringstream(node_lines.at(0)) >> count >> dim;
  EXPECT_EQ(dim, 3u);
  EXPECT_EQ(node_lines.size(), count + 1);
  for (std::size_t i = 1; i < node_lines.size(); ++i) {
    std::istringstream s(node_lines[i]);
    std::size_t id = 0;
    std::array<double, 3> p{};
    s >> id >> p[0] >> p[1] >> p[2];
    EXPECT_EQ(id, i);
    mesh.nodes.push_back(p);
  }
  const auto ele_lines = lines(dir / "pack.ele");
  std::size_t corners = 0, attributes = 0;
  std::istringstream(ele_lines.at(0)) >> count >> corners >> attributes;
  EXPECT_EQ(corners, 4u);
  EXPECT_EQ(attributes, 1u);
  EXPECT_EQ(ele_lines.size(), count + 1);
  for (std::size_t i = 1; i < ele_lines.size(); ++i) {
    std::istringstream s(ele_lines[i]);
    std::size_t id = 0;
    std::array<std::size_t, 4> t{};
    int region = -1;
    s >> id >> t[0] >> t[1] >> t[2] >> t[3] >> region;
    for (std::size_t& n : t) {
      EXPECT_GE(n, 1u);
      EXPECT_LE(n, mesh.nodes.size());
      --n;
    }
    mesh.tets.push_back(t);
    mesh.region.push_back(region);
  }
  return mesh;
}

double tet_volume(const ReadMesh& m, const std::array<std::size_t, 4>& t) {
  const auto& a = m.nodes[t[0]];
  Vec3 e[3];
  for (int k = 0; k < 3; ++k) {
    const auto& p = m.nodes[t[k + 1]];
    e[k] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
  }
  return kern::dot(kern::cross(e[0], e[1]), e[2]) / 6.0;
}

// The checks every mesh must pass, against the pack's cleaned surfaces (the same clean-up
// mesh_pack made: it depends on the pack and the radius only).
void expect_valid_mesh(const Pack& pack, const MeshResult& result, const fs::path& dir) {
  const CleanSurfaces clean = clean_contacts(pack, result.merge_radius_mm);
  EXPECT_EQ(clean.unresolved_contacts, 0u);
  const ReadMesh mesh = read_mesh(dir);
  EXPECT_EQ(mesh.nodes.size(), result.nodes);
  ASSERT_EQ(mesh.tets.size(), result.tetrahedra);

  const std::size_t n = pack.grains.size();
  std::vector<double> region_volume(n, 0.0);
  double pore = 0.0, total = 0.0, smallest = std::numeric_limits<double>::infinity();
  std::size_t non_positive = 0;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    const double v = tet_volume(mesh, mesh.tets[t]);
    smallest = std::min(smallest, v);
    if (!(v > 0.0)) ++non_positive;
    total += v;
    const int r = mesh.region[t];
    ASSERT_GE(r, 0);
    ASSERT_LE(r, static_cast<int>(n));
    if (r == 0) {
      pore += v;
    } else {
      region_volume[static_cast<std::size_t>(r - 1)] += v;
    }
  }
  EXPECT_EQ(non_positive, 0u) << "smallest tetrahedron " << smallest << " mm3";

  double grains = 0.0;
  for (std::size_t g = 0; g < n; ++g) {
    EXPECT_NEAR(region_volume[g], clean.grain_volume[g], 1e-6 * clean.grain_volume[g]) << "grain " << g;
    EXPECT_NEAR(result.region_volume_mm3[g], region_volume[g], 1e-9 * region_volume[g]) << "grain " << g;
    // Merging and snapping change a grain's volume only a little.
    EXPECT_NEAR(clean.grain_volume[g], pack.grains[g].volume, 0.02 * pack.grains[g].volume) << "grain " << g;
    grains += clean.grain_volume[g];
  }
  // The box (its corners are mesh nodes) minus the grains is the pore space.
  std::array<double, 3> lo = mesh.nodes[0], hi = mesh.nodes[0];
  for (const auto& p : mesh.nodes)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], p[k]);
      hi[k] = std::max(hi[k], p[k]);
    }
  const double box = (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
  EXPECT_NEAR(total, box, 1e-9 * box);
  EXPECT_NEAR(pore, box - grains, 1e-6 * (box - grains));
  EXPECT_NEAR(result.pore_volume_mm3, pore, 1e-9 * pore);
  EXPECT_GT(result.min_tet_volume_mm3, 0.0);
  EXPECT_NEAR(result.min_tet_volume_mm3, smallest, 1e-6 * smallest);

  // The VTK file has every cell.
  std::ifstream vtu(dir / "pack.vtu");
  std::stringstream text;
  text << vtu.rdbuf();
  EXPECT_NE(text.str().find("NumberOfCells=\"" + std::to_string(result.tetrahedra) + "\""), std::string::npos);
  EXPECT_NE(text.str().find("Name=\"grain\""), std::string::npos);
}

TEST(Mesher, IcosahedraTouchingVertexOnFace) {
  const Pack pack = two_icosahedra(0.0);
  const fs::path dir = temp_dir("vertex_on_face");
  const MeshResult result = mesh_pack(pack, {}, dir);
  expect_valid_mesh(pack, result, dir);
  // The touching vertex became a node of both grains; the contact moved next to nothing.
  const CleanSurfaces clean = clean_contacts(pack, result.merge_radius_mm);
  EXPECT_GE(clean.contact_nodes, 1u);
  EXPECT_GE(result.merged_nodes, 1u);
  EXPECT_LT(clean.max_volume_change, 1e-9);
  fs::remove_all(dir);
}

TEST(Mesher, IcosahedraNearlyTouchingAreMerged) {
  // A gap of half the merge radius is closed: the grains share a node and A grows by a cone of
  // that height over its vertex's fan (a quarter of a percent: an icosahedron's fan is large).
  const double radius = 0.004;
  const Pack pack = two_icosahedra(0.5 * radius);
  const fs::path dir = temp_dir("vertex_near_face");
  MeshOptions options;
  options.merge_radius_mm = radius;
  const MeshResult result = mesh_pack(pack, options, dir);
  expect_valid_mesh(pack, result, dir);
  const CleanSurfaces clean = clean_contacts(pack, radius);
  EXPECT_GE(clean.contact_nodes, 1u);
  EXPECT_GT(clean.max_volume_change, 0.0);
  EXPECT_LT(clean.max_volume_change, 1e-2);
  fs::remove_all(dir);
}

TEST(Mesher, IcosahedraTouchingEdgeOnEdge) {
  const Pack pack = icosahedra_edge_on_edge();
  const fs::path dir = temp_dir("edge_on_edge");
  const MeshResult result = mesh_pack(pack, {}, dir);
  expect_valid_mesh(pack, result, dir);
  // The crossing became a node of both grains (no vertex of either is near the other).
  const CleanSurfaces clean = clean_contacts(pack, result.merge_radius_mm);
  EXPECT_EQ(clean.contact_nodes, 1u);
  EXPECT_EQ(result.merged_nodes, 0u);
  fs::remove_all(dir);
}

TEST(Mesher, OverlappingGrainsAreAnError) {
  // A vertex 5 % of the sieve diameter deep inside the other grain is not a contact to clean up,
  // not even with the largest radius the default tries (3 %).
  const Pack pack = two_icosahedra(-0.02);
  const fs::path dir = temp_dir("overlap");
  // What TetGen prints (its child process shares this stderr; -V makes it talk) stays out of the
  // terminal: the attempt's message ends with its last lines instead.
  MeshOptions verbose;
  verbose.tetgen_switches = "V";
  ::testing::internal::CaptureStderr();
  try {
    mesh_pack(pack, verbose, dir);
    ADD_FAILURE() << "no error";
  } catch (const InputError&) {
    ADD_FAILURE() << "an overlap is not a bad option";
  } catch (const std::runtime_error& e) {
    const std::string printed = ::testing::internal::GetCapturedStderr();
    EXPECT_EQ(printed, "");
    const std::string what = e.what();
    EXPECT_NE(what.find("mesh:"), std::string::npos) << what;
    EXPECT_NE(what.find("(TetGen: "), std::string::npos) << what;
    // Where TetGen itself gave up, the PLC it was given is kept, named in the message, for
    // `tetgen -d`.
    const auto at = what.find("the PLC it was given: ");
    EXPECT_NE(at, std::string::npos) << what;  // TetGen stops on this overlap (segment recovery)
    if (at != std::string::npos) {
      const std::string rest = what.substr(at + 22);
      const fs::path plc = rest.substr(0, rest.find(' '));
      ASSERT_TRUE(fs::exists(plc)) << what;
      std::ifstream in(plc);
      std::string first;
      std::getline(in, first);
      EXPECT_EQ(first.rfind("# settle3d pack as a TetGen PLC", 0), 0u) << first;
    }
  }
  EXPECT_FALSE(fs::exists(dir / "pack.ele"));
  fs::remove_all(dir);
}

TEST(Mesher, MicaPlatesFaceOnFaceShareTheirContactArea) {
  const Pack pack = two_mica_plates();
  const fs::path dir = temp_dir("face_on_face");
  const MeshResult result = mesh_pack(pack, {}, dir);
  expect_valid_mesh(pack, result, dir);
  // The overlap of the two flat faces is one set of faces both grains share: its area is the
  // overlap's, a good part of a flat face.
  const CleanSurfaces clean = clean_contacts(pack, result.merge_radius_mm);
  double contact_area = 0.0, area0 = 0.0;
  for (const SurfaceFace& f : clean.faces) {
    const double a = 0.5 * kern::norm(kern::cross(clean.nodes[f.v[1]] - clean.nodes[f.v[0]],
                                                  clean.nodes[f.v[2]] - clean.nodes[f.v[0]]));
    if (f.outer != kPoreRegion) contact_area += a;
    if (f.inner == 0 || f.outer == 0) area0 += a;
  }
  EXPECT_GT(clean.contact_faces, 10u);
  EXPECT_GT(contact_area, 0.1 * area0);
  EXPECT_EQ(clean.separated_contacts, 0u);
  fs::remove_all(dir);
}

TEST(Mesher, SameInputSameFiles) {
  const Pack pack = two_mica_plates();
  const fs::path a = temp_dir("same_a"), b = temp_dir("same_b");
  mesh_pack(pack, {}, a);
  mesh_pack(pack, {}, b);
  for (const char* name : {"pack.node", "pack.ele", "pack.vtu"}) {
    std::ifstream fa(a / name, std::ios::binary), fb(b / name, std::ios::binary);
    std::stringstream sa, sb;
    sa << fa.rdbuf();
    sb << fb.rdbuf();
    EXPECT_EQ(sa.str(), sb.str()) << name;
  }
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(Mesher, OptionsAreCheckedAndTheRadiusReported) {
  const Pack pack = two_icosahedra(0.0);
  const fs::path dir = temp_dir("options");
  MeshOptions options;
  EXPECT_DOUBLE_EQ(mesh_pack(pack, options, dir).merge_radius_mm, 0.02 * 0.4);  // default
  options.merge_radius_mm = 0.003;
  options.tetgen_switches = "a0.001";
  const MeshResult result = mesh_pack(pack, options, dir);
  EXPECT_DOUBLE_EQ(result.merge_radius_mm, 0.003);
  expect_valid_mesh(pack, result, dir);

  for (double bad : {std::nan(""), std::numeric_limits<double>::infinity(), 0.5}) {
    MeshOptions o;
    o.merge_radius_mm = bad;
    EXPECT_THROW(mesh_pack(pack, o, dir), InputError) << bad;
  }
  for (const char* bad : {"r", "d", "o2", "q1.2 a", "c"}) {
    MeshOptions o;
    o.tetgen_switches = bad;
    EXPECT_THROW(mesh_pack(pack, o, dir), InputError) << bad;
  }
  EXPECT_THROW(mesh_pack(Pack{}, {}, dir), InputError);
  fs::remove_all(dir);
}

TEST(Mesher, ProgressNamesEachStage) {
  const Pack pack = two_icosahedra(0.0);
  const fs::path dir = temp_dir("progress");
  MeshOptions options;
  std::vector<std::string> stages;
  options.progress = [&](const std::string& s) { stages.push_back(s); };
  mesh_pack(pack, options, dir);
  ASSERT_EQ(stages.size(), 3u);
  EXPECT_NE(stages[0].find("cleaning up the contacts of 2 grains"), std::string::npos) << stages[0];
  EXPECT_NE(stages[1].find("TetGen"), std::string::npos) << stages[1];
  EXPECT_NE(stages[2].find("checking"), std::string::npos) << stages[2];
  fs::remove_all(dir);
}

// A settled pack (rotation model, ~450 grains): every contact cleaned up, TetGen succeeds.
TEST(Mesher, SettledPack) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  const Pack pack = run_scene(load_scene(std::string(SETTLE3D_SCENES) + "/quartz_medium_tr.toml"));
  ASSERT_GE(pack.grains.size(), 100u);
  const auto t1 = clock::now();
  const fs::path dir = temp_dir("pack");
  const MeshResult result = mesh_pack(pack, {}, dir);
  const auto t2 = clock::now();
  expect_valid_mesh(pack, result, dir);
  const auto t3 = clock::now();
  auto s = [](auto d) { return std::chrono::duration<double>(d).count(); };
  std::cout << "[ timing   ] " << pack.grains.size() << " grains: run " << s(t1 - t0) << " s, mesh "
            << s(t2 - t1) << " s (" << result.tetrahedra << " tetrahedra, " << result.merged_nodes
            << " nodes merged), checks " << s(t3 - t2) << " s\n";
  fs::remove_all(dir);
}

// --surfaces steiner (the fallback when -Y cannot recover a PLC's segments, as on the silt
// model): TetGen splits the surfaces with Steiner points, and each region still fills its grain's
// cleaned surface, to within TetGen's tolerance layer (1e-8 of the box diagonal, ten times, over
// the grain's area), the pore space the rest of the box.
TEST(Mesher, SteinerSurfacesFillTheSameRegions) {
  const Pack pack = run_scene(load_scene(std::string(SETTLE3D_SCENES) + "/quartz_medium_tr.toml"));
  const fs::path dir = temp_dir("steiner");
  MeshOptions options;
  options.surfaces = MeshOptions::Surfaces::steiner;
  const MeshResult result = mesh_pack(pack, options, dir);
  EXPECT_TRUE(result.boundary_steiner);
  EXPECT_EQ(result.switches.find('Y'), std::string::npos) << result.switches;
  EXPECT_EQ(result.switches.find('q'), std::string::npos) << result.switches;
  const CleanSurfaces clean = clean_contacts(pack, result.merge_radius_mm);
  const ReadMesh mesh = read_mesh(dir);
  ASSERT_EQ(mesh.tets.size(), result.tetrahedra);
  EXPECT_EQ(result.steiner_points, mesh.nodes.size() - clean.nodes.size() - 8);
  const std::size_t n = pack.grains.size();
  std::vector<double> region_volume(n, 0.0);
  double pore = 0.0, total = 0.0;
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (const auto& p : mesh.nodes) {
    lo = {std::min(lo.x, p[0]), std::min(lo.y, p[1]), std::min(lo.z, p[2])};
    hi = {std::max(hi.x, p[0]), std::max(hi.y, p[1]), std::max(hi.z, p[2])};
  }
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    const double v = tet_volume(mesh, mesh.tets[t]);
    ASSERT_GT(v, 0.0) << "tetrahedron " << t;
    total += v;
    (mesh.region[t] == 0 ? pore : region_volume[static_cast<std::size_t>(mesh.region[t] - 1)]) += v;
  }
  const double diagonal = kern::norm(hi - lo);
  double worst = 0.0;
  for (std::size_t g = 0; g < n; ++g) {
    const double layer = 10.0 * 1e-8 * diagonal * pack.grains[g].area;
    EXPECT_NEAR(region_volume[g], clean.grain_volume[g], std::max(1e-6 * clean.grain_volume[g], layer)) << "grain " << g;
    worst = std::max(worst, std::abs(region_volume[g] / clean.grain_volume[g] - 1.0));
  }
  EXPECT_NEAR(worst, result.max_region_volume_error_rel, 1e-9);
  const double box = (hi.x - lo.x) * (hi.y - lo.y) * (hi.z - lo.z);
  EXPECT_NEAR(total, box, 1e-9 * box);
  std::cout << "[ steiner  ] " << n << " grains: " << result.tetrahedra << " tetrahedra, " << result.steiner_points
            << " Steiner points, largest region volume error " << worst << "\n";
  fs::remove_all(dir);
}

// A grid of cubes, each split into six tetrahedra around its main diagonal (conforming), inner
// nodes moved at random when `jitter` > 0; region = cube index + 1.
TetSoup cube_grid(int n, double jitter, std::uint64_t seed) {
  TetSoup m;
  Rng rng(seed, 0);
  auto id = [&](int i, int j, int k) { return i + (n + 1) * (j + (n + 1) * k); };
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        const int c[3] = {i, j, k};
        for (int a = 0; a < 3; ++a) {
          const bool inner = c[a] > 0 && c[a] < n;
          m.points.push_back(c[a] + (inner ? jitter * (rng.uniform01() - 0.5) : 0.0));
        }
      }
  static const int paths[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (const auto& path : paths) {
          int c[3] = {i, j, k};
          int t[4];
          t[0] = id(c[0], c[1], c[2]);
          for (int s = 0; s < 3; ++s) {
            ++c[path[s]];
            t[s + 1] = id(c[0], c[1], c[2]);
          }
          const double* P = m.points.data();
          if (tet_signed_volume(P + 3 * t[0], P + 3 * t[1], P + 3 * t[2], P + 3 * t[3]) < 0) std::swap(t[2], t[3]);
          m.tets.insert(m.tets.end(), t, t + 4);
          m.region.push_back(1 + i + n * (j + n * k));
        }
  return m;
}

// Each face once (on the window's boundary) or twice (inside), every tetrahedron positive, every
// point inside the window, and the volume the window's.
void expect_conforming_window_mesh(const TetSoup& m, const std::array<double, 6>& w) {
  std::map<std::array<int, 3>, int> faces;
  static const int tf[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  double total = 0.0;
  std::size_t non_positive = 0;
  for (std::size_t t = 0; t < m.region.size(); ++t) {
    const int* v = m.tets.data() + 4 * t;
    const double vol = tet_signed_volume(&m.points[3 * v[0]], &m.points[3 * v[1]], &m.points[3 * v[2]], &m.points[3 * v[3]]);
    non_positive += !(vol > 0.0);
    total += vol;
    for (const auto& f : tf) {
      std::array<int, 3> key{v[f[0]], v[f[1]], v[f[2]]};
      std::sort(key.begin(), key.end());
      ++faces[key];
    }
  }
  EXPECT_EQ(non_positive, 0u);
  const double volume = (w[1] - w[0]) * (w[3] - w[2]) * (w[5] - w[4]);
  EXPECT_NEAR(total, volume, 1e-12 * volume);
  for (std::size_t i = 0; i < m.points.size(); ++i)
    ASSERT_TRUE(m.points[i] >= w[2 * (i % 3)] && m.points[i] <= w[2 * (i % 3) + 1]) << "point " << i / 3;
  std::size_t bad = 0;
  for (const auto& [key, count] : faces) {
    if (count == 2) continue;
    bool on_plane = false;
    for (int a = 0; a < 3 && count == 1; ++a)
      for (int e = 0; e < 2; ++e) {
        const double x = w[2 * a + e];
        on_plane = on_plane || (m.points[3 * key[0] + a] == x && m.points[3 * key[1] + a] == x && m.points[3 * key[2] + a] == x);
      }
    bad += !on_plane;
  }
  EXPECT_EQ(bad, 0u) << "faces that are neither shared by two tetrahedra nor on the window";
}

TEST(WindowClip, CubeGridCutExactlyAndConforming) {
  Rng rng(11, 0);
  for (int trial = 0; trial < 8; ++trial) {
    const int n = 4;
    const TetSoup grid = cube_grid(n, trial <= 1 ? 0.0 : 0.6, 100 + trial);
    std::array<double, 6> w{};
    for (int a = 0; a < 3; ++a) {
      // Trial 1 puts the planes through grid nodes (points on the planes, faces in them).
      w[2 * a] = trial == 1 ? 1.0 : 0.2 + 1.5 * rng.uniform01();
      w[2 * a + 1] = trial == 1 ? 3.0 : 2.3 + 1.5 * rng.uniform01();
    }
    const TetSoup cut = clip_to_window(grid, w);
    expect_conforming_window_mesh(cut, w);
    if (trial <= 1) {  // straight cubes: each region keeps its cube's part of the window exactly
      std::vector<double> by_region(n * n * n + 1, 0.0);
      for (std::size_t t = 0; t < cut.region.size(); ++t) {
        const int* v = cut.tets.data() + 4 * t;
        by_region[cut.region[t]] +=
            tet_signed_volume(&cut.points[3 * v[0]], &cut.points[3 * v[1]], &cut.points[3 * v[2]], &cut.points[3 * v[3]]);
      }
      for (int c = 0; c < n * n * n; ++c) {
        const int idx[3] = {c % n, (c / n) % n, c / (n * n)};
        double expected = 1.0;
        for (int a = 0; a < 3; ++a)
          expected *= std::max(0.0, std::min<double>(idx[a] + 1, w[2 * a + 1]) - std::max<double>(idx[a], w[2 * a]));
        EXPECT_NEAR(by_region[c + 1], expected, 1e-12) << "cube " << c << " trial " << trial;
      }
    }
  }
}

// mesh --window: the grains that reach into a 1 mm window, cut exactly at its planes; the cut
// faces on the planes carry marker -2 in pack.face; regions keep the grains' ids.
TEST(Mesher, WindowCutsTheGrainsAtItsPlanes) {
  const Pack pack = run_scene(load_scene(std::string(SETTLE3D_SCENES) + "/quartz_medium_tr.toml"));
  const fs::path dir = temp_dir("window");
  MeshOptions o;
  o.window = std::array<double, 6>{1.0, 2.0, 0.8, 1.8, 1.1, 2.1};
  const MeshResult r = mesh_pack(pack, o, dir);
  const ReadMesh mesh = read_mesh(dir);
  TetSoup soup;
  for (const auto& p : mesh.nodes) soup.points.insert(soup.points.end(), p.begin(), p.end());
  for (const auto& t : mesh.tets)
    for (std::size_t k : t) soup.tets.push_back(static_cast<int>(k));
  soup.region = mesh.region;
  expect_conforming_window_mesh(soup, *o.window);
  EXPECT_NEAR(r.window_volume_mm3, 1.0, 1e-12);
  EXPECT_GT(r.window_grains, 10u);
  EXPECT_LT(r.window_grains, pack.grains.size());
  // The grains' volume in the window: the exact clip of the settled grains, up to the clean-up's
  // small changes (nodes merged at contacts).
  Region window;
  window.lo = {1.0, 0.8, 1.1};
  window.hi = {2.0, 1.8, 2.1};
  const RegionPorosity exact = porosity_in(pack, window);
  double grains = 0.0;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    if (mesh.region[t] > 0) grains += tet_volume(mesh, mesh.tets[t]);
  EXPECT_NEAR(grains, exact.grain_volume_mm3, 0.01 * exact.grain_volume_mm3);
  EXPECT_NEAR(r.pore_volume_mm3, 1.0 - grains, 1e-9);
  // pack.face: the -2 faces lie on the window's planes and add up to the area reported.
  std::ifstream in(dir / "pack.face");
  std::string line;
  std::size_t cut = 0, header = 0;
  double area = 0.0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header++ == 0) continue;
    std::istringstream s(line);
    std::size_t id, a, b, c;
    int marker;
    s >> id >> a >> b >> c >> marker;
    if (marker != -2) continue;
    ++cut;
    const auto &p = mesh.nodes[a - 1], &q = mesh.nodes[b - 1], &u = mesh.nodes[c - 1];
    bool on_plane = false;
    for (int k = 0; k < 3; ++k)
      for (double x : {(*o.window)[2 * k], (*o.window)[2 * k + 1]}) on_plane = on_plane || (p[k] == x && q[k] == x && u[k] == x);
    EXPECT_TRUE(on_plane) << line;
    const Vec3 e1{q[0] - p[0], q[1] - p[1], q[2] - p[2]}, e2{u[0] - p[0], u[1] - p[1], u[2] - p[2]};
    const Vec3 n = kern::cross(e1, e2);
    area += 0.5 * std::sqrt(kern::dot(n, n));
  }
  EXPECT_EQ(cut, r.window_cut_faces);
  EXPECT_GT(cut, 0u);
  EXPECT_NEAR(area, r.window_cut_area_mm2, 1e-9 * area);
  fs::remove_all(dir);
}

// A TetGen that runs past the time limit is stopped, and that is an error naming the limit.
TEST(Mesher, TetGenPastItsTimeLimitIsStopped) {
  const Pack pack = run_scene(load_scene(std::string(SETTLE3D_SCENES) + "/quartz_medium_t.toml"));
  MeshOptions o;
  o.merge_radius_mm = 0.004;
  o.tetgen_time_limit_s = 0.001;
  try {
    mesh_pack(pack, o, temp_dir("time_limit"));
    FAIL() << "finished within 1 ms";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("did not finish within 0.001 s"), std::string::npos) << e.what();
  }
}

// Fail fast: once TetGen's quality refinement has run out of time at one merge radius, the
// other default radii are not tried (each spent the whole limit again: 4 x the limit).
TEST(Mesher, ATimedOutRefinementEndsTheExactAttempts) {
  const Pack pack = run_scene(load_scene(std::string(SETTLE3D_SCENES) + "/quartz_medium_t.toml"));
  MeshOptions o;
  o.tetgen_time_limit_s = 0.001;
  o.surfaces = MeshOptions::Surfaces::exact;
  std::vector<std::string> lines;
  o.progress = [&](const std::string& line) { lines.push_back(line); };
  try {
    mesh_pack(pack, o, temp_dir("time_limit_fast"));
    FAIL() << "finished within 1 ms";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    std::size_t timeouts = 0;
    for (std::size_t at = what.find("did not finish"); at != std::string::npos; at = what.find("did not finish", at + 1))
      ++timeouts;
    EXPECT_EQ(timeouts, 1u) << what;
    EXPECT_NE(what.find("--window"), std::string::npos) << what;           // what may help
    EXPECT_NE(what.find("--surfaces steiner"), std::string::npos) << what;
  }
  bool skipped = false;
  for (const std::string& l : lines) skipped = skipped || l.find("the other merge radii are skipped") != std::string::npos;
  EXPECT_TRUE(skipped);
}

TEST(Mesher, WindowOutsideTheBoxIsRefused) {
  const Pack pack = two_icosahedra(0.0);
  MeshOptions o;
  o.window = std::array<double, 6>{0.5, 0.2, 0, 1, 0, 1};
  EXPECT_THROW(mesh_pack(pack, o, temp_dir("bad_window")), InputError);
}

}  // namespace
// TetGen's output cut to what explains a failure (tetgen_log.h): its last lines that say
// something, banners and blank lines dropped, at most three, in order.
TEST(TetgenLog, LastLinesThatSaySomething) {
  EXPECT_EQ(tetgen_last_lines(""), "");
  EXPECT_EQ(tetgen_last_lines("\n \n***\n"), "");
  const std::string log =
      "Delaunizing vertices...\n"
      "  Recovering segments.\n\n"
      "!! !! !! !! !! !! !!\n"
      "BUG Report! Please report this bug to hsi@wias-berlin.de. Include\n"
      "  the message above, your input data set, and the exact\r\n"
      "=================================================\n"
      "tetgen: predicates.cxx:1234: Assertion `0' failed.   \n";
  EXPECT_EQ(tetgen_last_lines(log),
            "BUG Report! Please report this bug to hsi@wias-berlin.de. Include / the message above, your input data "
            "set, and the exact / tetgen: predicates.cxx:1234: Assertion `0' failed.");
  EXPECT_EQ(tetgen_last_lines(log, 1), "tetgen: predicates.cxx:1234: Assertion `0' failed.");
  EXPECT_EQ(tetgen_last_lines("no newline at the end"), "no newline at the end");
}

}  // namespace s3d

// Exports (STL, VTP, voxel image) read back with readers written here from the format
// descriptions, not from the writers' code. The voxel image is judged against independent truth:
// the exact porosity of the analysis (box_clip) for a real pack, and a winding-number
// point-in-mesh test for grains whose vertices and edges lie exactly on the rows of voxel centres,
// where ray parity is easiest to get wrong.
#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <regex>
#include <sstream>

#include "atomic_file.h"
#include "icosphere.h"
#include "settle3d/analysis.h"
#include "settle3d/errors.h"
#include "settle3d/exports.h"
#include "settle3d/simulation.h"

namespace s3d {
namespace {

namespace fs = std::filesystem;
using Tri = std::array<std::uint32_t, 3>;
using P3 = std::array<double, 3>;

// ---- Files ---------------------------------------------------------------------------------------

// A fresh, empty folder per test, removed with everything in it at the end.
struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& name)
      : path(fs::temp_directory_path() / ("settle3d_export_" + std::to_string(::getpid()) + "_" + name)) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> folder_entries(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// Little-endian decoding, byte by byte (independent of the host).
std::uint64_t le(const std::string& s, std::size_t at, int bytes) {
  std::uint64_t v = 0;
  for (int k = bytes - 1; k >= 0; --k) v = (v << 8) | static_cast<unsigned char>(s.at(at + k));
  return v;
}
float le_f32(const std::string& s, std::size_t at) { return std::bit_cast<float>(static_cast<std::uint32_t>(le(s, at, 4))); }
double le_f64(const std::string& s, std::size_t at) { return std::bit_cast<double>(le(s, at, 8)); }

// ---- Test packs ----------------------------------------------------------------------------------

struct Shape {
  std::vector<P3> vertices;
  std::vector<Tri> triangles;
};

P3 sub(P3 a, P3 b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
P3 cross(P3 a, P3 b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }
double dot(P3 a, P3 b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double norm(P3 a) { return std::sqrt(dot(a, a)); }

// Turns every triangle of a convex shape outward (counter-clockwise seen from outside).
void orient_outward(Shape& s) {
  P3 c{0, 0, 0};
  for (const P3& v : s.vertices)
    for (int a = 0; a < 3; ++a) c[a] += v[a] / static_cast<double>(s.vertices.size());
  for (Tri& t : s.triangles) {
    const P3 n = cross(sub(s.vertices[t[1]], s.vertices[t[0]]), sub(s.vertices[t[2]], s.vertices[t[0]]));
    if (dot(n, sub(s.vertices[t[0]], c)) < 0) std::swap(t[1], t[2]);
  }
}

Shape box_shape(P3 lo, P3 hi) {
  Shape s;
  for (int i = 0; i < 8; ++i) s.vertices.push_back({i & 1 ? hi[0] : lo[0], i & 2 ? hi[1] : lo[1], i & 4 ? hi[2] : lo[2]});
  const std::uint32_t quads[6][4] = {{0, 2, 6, 4}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 5, 7, 6}};
  for (const auto& q : quads) {
    s.triangles.push_back({q[0], q[1], q[2]});
    s.triangles.push_back({q[0], q[2], q[3]});
  }
  orient_outward(s);
  return s;
}

Shape octahedron(P3 c, double r) {
  Shape s;
  for (int a = 0; a < 3; ++a)
    for (double sign : {-1.0, 1.0}) {
      P3 v = c;
      v[a] += sign * r;
      s.vertices.push_back(v);
    }
  for (std::uint32_t x : {0u, 1u})
    for (std::uint32_t y : {2u, 3u})
      for (std::uint32_t z : {4u, 5u}) s.triangles.push_back({x, y, z});
  orient_outward(s);
  return s;
}

Shape sphere(int level, P3 c, double r) {
  const Icosphere ico = make_icosphere(level);
  Shape s;
  for (const Vec3& v : ico.vertices) s.vertices.push_back({c[0] + r * v.x, c[1] + r * v.y, c[2] + r * v.z});
  for (const Triangle& t : ico.topology.triangles) s.triangles.push_back({t.v[0], t.v[1], t.v[2]});
  return s;
}

Shape moved(Shape s, P3 d) {
  for (P3& v : s.vertices)
    for (int a = 0; a < 3; ++a) v[a] += d[a];
  return s;
}

Scene test_scene(P3 origin, P3 size) {
  Scene scene;
  scene.box_origin = origin;
  scene.box_size = size;
  GrainKind quartz, feldspar;
  quartz.type = "quartz";
  feldspar.type = "feldspar";
  quartz.fractions = {{"medium_sand", 0.2, 0.63, 50.0}};
  feldspar.fractions = {{"medium_sand", 0.2, 0.63, 50.0}};
  scene.grains = {quartz, feldspar};
  return scene;
}

// A pack of the shapes (one pack topology per distinct mesh topology, so grains of different
// refinement mix), with the grain records filled from the meshes: volume and centroid by the
// divergence theorem, diameter over vertex pairs.
Pack make_pack(const Scene& scene, const std::vector<Shape>& shapes, const std::vector<std::uint32_t>& kinds) {
  Pack pack;
  pack.scene = scene;
  for (std::size_t g = 0; g < shapes.size(); ++g) {
    const Shape& s = shapes[g];
    const PackShape topology{static_cast<std::uint32_t>(s.vertices.size()), s.triangles};
    PackGrain pg;
    pg.shape = static_cast<std::uint32_t>(std::find(pack.shapes.begin(), pack.shapes.end(), topology) - pack.shapes.begin());
    if (pg.shape == pack.shapes.size()) pack.shapes.push_back(topology);
    pg.first_vertex = pack.vertices.size() / 3;
    pg.kind = kinds.at(g);
    P3 moment{0, 0, 0};
    for (const Tri& t : s.triangles) {
      const P3 a = s.vertices[t[0]], b = s.vertices[t[1]], c = s.vertices[t[2]];
      const double v6 = dot(a, cross(b, c));
      pg.volume += v6 / 6.0;
      for (int k = 0; k < 3; ++k) moment[k] += v6 * (a[k] + b[k] + c[k]) / 24.0;
    }
    for (int k = 0; k < 3; ++k) pg.cg[k] = moment[k] / pg.volume;
    for (const P3& a : s.vertices)
      for (const P3& b : s.vertices) pg.max_diameter = std::max(pg.max_diameter, norm(sub(a, b)));
    // Any size below the largest diameter, so that an export mixing the two up is caught.
    pg.sieve_diameter = std::cbrt(6.0 * pg.volume / M_PI);
    pack.grains.push_back(pg);
    for (const P3& v : s.vertices) pack.vertices.insert(pack.vertices.end(), v.begin(), v.end());
  }
  return pack;
}

// The real thing: a translation-only pack of medium quartz sand (about 0.1 s), made once.
const Pack& medium_pack() {
  static const Pack pack = run_scene(load_scene(std::string(SETTLE3D_SCENES) + "/quartz_medium_t.toml"));
  return pack;
}

// ---- Readers -------------------------------------------------------------------------------------

struct StlFacet {
  std::array<float, 3> normal;
  std::array<std::array<float, 3>, 3> v;
  std::uint16_t attribute;
};

std::vector<StlFacet> read_binary_stl(const std::string& s, std::string& header) {
  EXPECT_GE(s.size(), 84u);
  header = s.substr(0, 80);
  const std::uint64_t n = le(s, 80, 4);
  EXPECT_EQ(s.size(), 84 + 50 * n);
  std::vector<StlFacet> out(n);
  for (std::uint64_t t = 0; t < n; ++t) {
    const std::size_t at = 84 + 50 * t;
    for (int k = 0; k < 3; ++k) out[t].normal[k] = le_f32(s, at + 4 * k);
    for (int v = 0; v < 3; ++v)
      for (int k = 0; k < 3; ++k) out[t].v[v][k] = le_f32(s, at + 12 + 12 * v + 4 * k);
    out[t].attribute = static_cast<std::uint16_t>(le(s, at + 48, 2));
  }
  return out;
}

struct AsciiSolid {
  std::string name;
  std::vector<std::array<P3, 3>> facets;
  std::vector<P3> normals;
};

std::vector<AsciiSolid> read_ascii_stl(const std::string& s) {
  std::istringstream in(s);
  std::vector<AsciiSolid> solids;
  std::string word;
  auto expect = [&](const char* w) {
    in >> word;
    EXPECT_EQ(word, w);
  };
  auto point = [&] {
    P3 p;
    std::string t;
    for (double& x : p) {
      in >> t;
      x = std::stod(t);
    }
    return p;
  };
  while (in >> word) {
    EXPECT_EQ(word, "solid");
    AsciiSolid solid;
    in >> solid.name;
    while (in >> word && word == "facet") {
      expect("normal");
      solid.normals.push_back(point());
      expect("outer");
      expect("loop");
      std::array<P3, 3> f;
      for (P3& v : f) {
        expect("vertex");
        v = point();
      }
      expect("endloop");
      expect("endfacet");
      solid.facets.push_back(f);
    }
    EXPECT_EQ(word, "endsolid");
    in >> word;
    EXPECT_EQ(word, solid.name);
    solids.push_back(std::move(solid));
  }
  return solids;
}

// VTK XML PolyData with raw appended data: the XML part parsed for pieces and arrays, each array
// read from the appended block at its offset (UInt64 byte count, then the values).
struct VtpArray {
  std::string section, type, name;
  int components = 1;
  std::uint64_t offset = 0;
};
struct Vtp {
  std::map<std::string, std::string> piece, file;
  std::vector<VtpArray> arrays;
  std::string appended;  // bytes after the '_' marker

  const VtpArray& array(const std::string& name) const {
    for (const VtpArray& a : arrays)
      if (a.name == name) return a;
    throw std::runtime_error("no array " + name);
  }
  std::uint64_t count(const std::string& name, int value_bytes) const {
    const std::uint64_t bytes = le(appended, array(name).offset, 8);
    EXPECT_EQ(bytes % value_bytes, 0u);
    return bytes / value_bytes;
  }
  std::int64_t integer(const std::string& name, std::uint64_t i, int bytes) const {
    const std::uint64_t v = le(appended, array(name).offset + 8 + i * bytes, bytes);
    return bytes == 4 ? static_cast<std::int32_t>(v) : static_cast<std::int64_t>(v);
  }
  double real(const std::string& name, std::uint64_t i) const { return le_f64(appended, array(name).offset + 8 + 8 * i); }
};

std::map<std::string, std::string> attributes(const std::string& tag) {
  std::map<std::string, std::string> out;
  static const std::regex attr(R"re((\w+)="([^"]*)")re");
  for (auto it = std::sregex_iterator(tag.begin(), tag.end(), attr); it != std::sregex_iterator(); ++it)
    out[(*it)[1]] = (*it)[2];
  return out;
}

Vtp read_vtp(const std::string& s) {
  Vtp vtp;
  const std::size_t data_tag = s.find("<AppendedData encoding=\"raw\">");
  EXPECT_NE(data_tag, std::string::npos);
  const std::size_t marker = s.find('_', data_tag);
  vtp.appended = s.substr(marker + 1);
  const std::string xml = s.substr(0, data_tag);
  EXPECT_EQ(xml.rfind("<?xml", 0), 0u);
  static const std::regex tag(R"re(<(/?)(\w+)([^>]*)>)re");
  std::string section;
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), tag); it != std::sregex_iterator(); ++it) {
    const bool closing = (*it)[1] == "/";
    const std::string name = (*it)[2];
    if (name == "VTKFile") vtp.file = attributes((*it)[3]);
    if (name == "Piece" && !closing) vtp.piece = attributes((*it)[3]);
    if (name == "CellData" || name == "PointData" || name == "Points" || name == "Polys") section = closing ? "" : name;
    if (name == "DataArray") {
      auto a = attributes((*it)[3]);
      EXPECT_EQ(a["format"], "appended") << a["Name"];
      vtp.arrays.push_back({section, a["type"], a["Name"], a.count("NumberOfComponents") ? std::stoi(a["NumberOfComponents"]) : 1,
                            std::stoull(a["offset"])});
    }
  }
  return vtp;
}

// MetaImage header: "Key = Value" lines, in order, up to ElementDataFile, where MetaIO stops.
std::vector<std::pair<std::string, std::string>> read_mhd(const fs::path& p) {
  std::vector<std::pair<std::string, std::string>> out;
  std::istringstream in(slurp(p));
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t eq = line.find(" = ");
    EXPECT_NE(eq, std::string::npos) << line;
    out.emplace_back(line.substr(0, eq), line.substr(eq + 3));
    if (out.back().first == "ElementDataFile") break;
  }
  return out;
}

// The header as pnextract reads it (libvoxel's readFromHeader, ImperialCollegeLondon/pnextract,
// rewritten from its description): per line a key, a separator and the rest; known keys are read,
// the first unknown one ends the header (the rest goes to its keyword processor, which skips
// '#' comments). Lengths are multiplied by `Unit` (metres per header unit) when the header has it,
// else by 1e-6 when the spacing is above 0.02 (then taken as micrometres), else by 1 (metres).
struct PnextractHeader {
  std::array<double, 3> spacing_m{}, offset_m{};
  std::array<long, 3> dims{};
  std::string data_file;
  bool unit_key = false;
  std::string first_unknown_key;
};
PnextractHeader read_mhd_as_pnextract(const std::string& text) {
  static const std::vector<std::string> skipped = {"ObjectType", "NDims", "ElementType", "BinaryData",
                                                   "BinaryDataByteOrderMSB", "ElementByteOrderMSB", "CompressedData",
                                                   "CompressedDataSize", "TransformMatrix", "ElementNumberOfChannels",
                                                   "CenterOfRotation", "AnatomicalOrientation", "HeaderSize"};
  PnextractHeader h;
  double unit = 1.0;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string key, separator;
    if (!(ls >> key >> separator)) break;
    if (key == "Offset") ls >> h.offset_m[0] >> h.offset_m[1] >> h.offset_m[2];
    else if (key == "ElementSize" || key == "ElementSpacing") ls >> h.spacing_m[0] >> h.spacing_m[1] >> h.spacing_m[2];
    else if (key == "DimSize") ls >> h.dims[0] >> h.dims[1] >> h.dims[2];
    else if (key == "ElementDataFile") ls >> h.data_file;
    else if (key == "Unit") h.unit_key = static_cast<bool>(ls >> unit);
    else if (std::find(skipped.begin(), skipped.end(), key) == skipped.end()) {
      h.first_unknown_key = key;
      break;
    }
  }
  if (!h.unit_key && h.spacing_m[0] > 0.02) unit = 1e-6;
  for (int a = 0; a < 3; ++a) {
    h.spacing_m[a] *= unit;
    h.offset_m[a] *= unit;
  }
  return h;
}
std::string mhd_value(const std::vector<std::pair<std::string, std::string>>& h, const std::string& key) {
  for (const auto& [k, v] : h)
    if (k == key) return v;
  return "<missing " + key + ">";
}
std::vector<double> numbers(const std::string& s) {
  std::istringstream in(s);
  std::vector<double> out;
  std::string t;
  while (in >> t) out.push_back(std::stod(t));
  return out;
}

// A voxel image read back through its header.
struct Image {
  std::array<std::uint64_t, 3> dims{};
  std::string data;
  int bytes = 1;
  std::uint64_t at(std::uint64_t i, std::uint64_t j, std::uint64_t k) const {
    return le(data, bytes * (i + dims[0] * (j + dims[1] * k)), bytes);
  }
  std::uint64_t count(std::uint64_t value) const {
    std::uint64_t n = 0;
    for (std::size_t v = 0; v < data.size() / bytes; ++v) n += le(data, v * bytes, bytes) == value;
    return n;
  }
};

Image read_image(const fs::path& mhd) {
  const auto h = read_mhd(mhd);
  Image im;
  const auto d = numbers(mhd_value(h, "DimSize"));
  EXPECT_EQ(d.size(), 3u);
  for (int a = 0; a < 3 && a < static_cast<int>(d.size()); ++a) im.dims[a] = static_cast<std::uint64_t>(d[a]);
  const std::string type = mhd_value(h, "ElementType");
  im.bytes = type == "MET_UINT" ? 4 : 1;
  EXPECT_TRUE(type == "MET_UINT" || type == "MET_UCHAR") << type;
  im.data = slurp(mhd.parent_path() / mhd_value(h, "ElementDataFile"));
  EXPECT_EQ(im.data.size(), im.bytes * im.dims[0] * im.dims[1] * im.dims[2]);
  return im;
}

// ---- Reference point-in-mesh ---------------------------------------------------------------------

// Generalised winding number (sum of signed solid angles, Van Oosterom & Strackee): 1 inside a
// closed outward mesh, 0 outside. Independent of rays and their ties; meaningless on the surface
// itself, where the triangle under the point contributes +-1/2 or nothing by the sign of a zero.
double winding_number(const Shape& s, P3 p) {
  double sum = 0.0;
  for (const Tri& t : s.triangles) {
    const P3 a = sub(s.vertices[t[0]], p), b = sub(s.vertices[t[1]], p), c = sub(s.vertices[t[2]], p);
    const double la = norm(a), lb = norm(b), lc = norm(c);
    sum += 2.0 * std::atan2(dot(a, cross(b, c)), la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la);
  }
  return sum / (4.0 * std::numbers::pi);
}

// Distance from p to triangle abc (closest point by Voronoi regions, Ericson's "Real-Time
// Collision Detection" 5.1.5).
double distance_to_triangle(P3 p, P3 a, P3 b, P3 c) {
  auto at = [](P3 o, P3 u, double s, P3 w, double t) {
    return P3{o[0] + s * u[0] + t * w[0], o[1] + s * u[1] + t * w[1], o[2] + s * u[2] + t * w[2]};
  };
  const P3 ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return norm(ap);
  const P3 bp = sub(p, b);
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return norm(bp);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return norm(sub(p, at(a, ab, d1 / (d1 - d3), ac, 0)));
  const P3 cp = sub(p, c);
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return norm(cp);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return norm(sub(p, at(a, ab, 0, ac, d2 / (d2 - d6))));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return norm(sub(p, at(b, sub(c, b), w, ab, 0)));
  }
  const double denom = 1.0 / (va + vb + vc);
  return norm(sub(p, at(a, ab, vb * denom, ac, vc * denom)));
}

bool on_surface(const Shape& s, P3 p) {
  for (const Tri& t : s.triangles)
    if (distance_to_triangle(p, s.vertices[t[0]], s.vertices[t[1]], s.vertices[t[2]]) < 1e-12) return true;
  return false;
}

P3 centre_of(const Scene& scene, double v, std::uint64_t i, std::uint64_t j, std::uint64_t k) {
  const std::uint64_t idx[3] = {i, j, k};
  P3 p;
  for (int a = 0; a < 3; ++a) p[a] = scene.box_origin[a] + (static_cast<double>(idx[a]) + 0.5) * v;
  return p;
}

// Every voxel centre off the surface must be classified as the winding number says; centres on
// the surface (where "inside" is a matter of convention) may go either way. Returns how many
// centres were on the surface. The shapes have dyadic vertices, so a centre is on the surface
// exactly or a good way off it.
int expect_matches_winding(const Pack& pack, const Shape& s, double v, const Image& im) {
  P3 lo{1e9, 1e9, 1e9}, hi{-1e9, -1e9, -1e9};
  for (const P3& p : s.vertices)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
  int on_surface_count = 0, wrong = 0;
  for (std::uint64_t k = 0; k < im.dims[2]; ++k)
    for (std::uint64_t j = 0; j < im.dims[1]; ++j)
      for (std::uint64_t i = 0; i < im.dims[0]; ++i) {
        const P3 p = centre_of(pack.scene, v, i, j, k);
        const bool in_box = p[0] >= lo[0] && p[0] <= hi[0] && p[1] >= lo[1] && p[1] <= hi[1] && p[2] >= lo[2] && p[2] <= hi[2];
        if (in_box && on_surface(s, p)) {
          ++on_surface_count;
          continue;
        }
        const double w = in_box ? winding_number(s, p) : 0.0;
        EXPECT_NEAR(w, std::round(w), 1e-9);
        EXPECT_TRUE(std::round(w) == 0.0 || std::round(w) == 1.0) << w;
        const std::uint64_t expected = std::round(w) == 1.0 ? 1 : 0;
        if (im.at(i, j, k) != expected && ++wrong <= 10)
          ADD_FAILURE() << "voxel (" << i << ", " << j << ", " << k << ") at " << p[0] << " " << p[1] << " " << p[2]
                        << ": winding " << w << ", image " << im.at(i, j, k);
      }
  EXPECT_EQ(wrong, 0);
  return on_surface_count;
}

// ---- STL -----------------------------------------------------------------------------------------

TEST(ExportStl, BinaryReadsBackWithGrainIds) {
  const Scene scene = test_scene({0, 0, 0}, {2, 2, 2});
  const Pack pack = make_pack(scene, {sphere(1, {0.5, 0.5, 0.5}, 0.3), sphere(1, {1.3, 0.4, 0.6}, 0.25), sphere(1, {0.9, 1.2, 1.1}, 0.35)},
                              {0, 1, 0});
  const TempDir tmp("stl_binary");
  const fs::path& dir = tmp.path;
  write_stl(pack, dir / "pack.stl");
  std::string header;
  const auto facets = read_binary_stl(slurp(dir / "pack.stl"), header);
  EXPECT_NE(header.rfind("solid", 0), 0u) << "a binary STL header starting with 'solid' passes for ASCII";
  EXPECT_NE(header.find("grain id + 1"), std::string::npos) << header;
  ASSERT_EQ(facets.size(), pack.triangle_count());
  std::size_t next = 0;
  for (std::size_t g = 0; g < pack.grains.size(); ++g) {
    for (const auto& tri : pack.triangles_of(g)) {
      const StlFacet& f = facets[next++];
      EXPECT_EQ(f.attribute, g + 1);
      std::array<P3, 3> v;
      for (int c = 0; c < 3; ++c) {
        v[c] = pack.vertex(g, tri[c]);
        for (int k = 0; k < 3; ++k) {
          EXPECT_EQ(f.v[c][k], static_cast<float>(v[c][k]));  // float32 rounding of the exact vertex
          EXPECT_NEAR(f.v[c][k], v[c][k], 1e-7 * std::abs(v[c][k]));
        }
      }
      // Unit normal, outward, agreeing with the counter-clockwise vertex order.
      const P3 n{f.normal[0], f.normal[1], f.normal[2]};
      EXPECT_NEAR(norm(n), 1.0, 1e-6);
      const P3 geometric = cross(sub(v[1], v[0]), sub(v[2], v[0]));
      EXPECT_NEAR(dot(n, geometric) / norm(geometric), 1.0, 1e-6);
      EXPECT_GT(dot(n, sub(v[0], pack.grains[g].cg)), 0.0);
    }
  }
}

TEST(ExportStl, AttributeWrapsAfter65535Grains) {
  // Tetrahedra, the smallest closed grain: 65537 of them make grain ids 65535 and 65536, whose
  // attributes are 65536 mod 65536 = 0 and 1.
  Shape tet;
  tet.vertices = {{0, 0, 0}, {0.01, 0, 0}, {0, 0.01, 0}, {0, 0, 0.01}};
  tet.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  Pack pack = make_pack(test_scene({0, 0, 0}, {1, 1, 1}), {tet}, {0});
  pack.grains.resize(65537, pack.grains[0]);
  const std::vector<double> one = pack.vertices;
  for (std::size_t g = 1; g < pack.grains.size(); ++g) pack.vertices.insert(pack.vertices.end(), one.begin(), one.end());
  const TempDir tmp("stl_wrap");
  const fs::path& dir = tmp.path;
  write_stl(pack, dir / "many.stl");
  std::string header;
  const auto facets = read_binary_stl(slurp(dir / "many.stl"), header);
  ASSERT_EQ(facets.size(), 4u * 65537);
  EXPECT_EQ(facets[4 * 65534].attribute, 65535);
  EXPECT_EQ(facets[4 * 65535].attribute, 0);
  EXPECT_EQ(facets[4 * 65536 + 3].attribute, 1);
}

TEST(ExportStl, AsciiHasOneNamedSolidPerGrainWithExactVertices) {
  const Pack& pack = medium_pack();
  ASSERT_GT(pack.grains.size(), 10u);
  const TempDir tmp("stl_ascii");
  const fs::path& dir = tmp.path;
  write_stl_ascii(pack, dir / "pack.stl");
  const auto solids = read_ascii_stl(slurp(dir / "pack.stl"));
  ASSERT_EQ(solids.size(), pack.grains.size());
  for (std::size_t g = 0; g < solids.size(); ++g) {
    EXPECT_EQ(solids[g].name, "grain_" + std::to_string(g));
    const auto& tris = pack.triangles_of(g);
    ASSERT_EQ(solids[g].facets.size(), tris.size());
    for (std::size_t t = 0; t < tris.size(); ++t) {
      for (int c = 0; c < 3; ++c) EXPECT_EQ(solids[g].facets[t][c], pack.vertex(g, tris[t][c]));
      EXPECT_NEAR(norm(solids[g].normals[t]), 1.0, 1e-12);
    }
  }
  // And the binary one of the same pack: every triangle, ids in order.
  write_stl(pack, dir / "pack_binary.stl");
  std::string header;
  const auto facets = read_binary_stl(slurp(dir / "pack_binary.stl"), header);
  ASSERT_EQ(facets.size(), pack.triangle_count());
  std::size_t f = 0;
  for (std::size_t g = 0; g < pack.grains.size(); ++g)
    for (std::size_t t = 0; t < pack.triangles_of(g).size(); ++t, ++f) ASSERT_EQ(facets[f].attribute, (g + 1) & 0xFFFF);
}

// ---- VTP -----------------------------------------------------------------------------------------

TEST(ExportVtp, PointsCellsAndCellDataReadBack) {
  const Pack& pack = medium_pack();
  const TempDir tmp("vtp");
  const fs::path& dir = tmp.path;
  write_vtp(pack, dir / "pack.vtp");
  const Vtp vtp = read_vtp(slurp(dir / "pack.vtp"));
  EXPECT_EQ(vtp.file.at("type"), "PolyData");
  EXPECT_EQ(vtp.file.at("byte_order"), "LittleEndian");
  EXPECT_EQ(vtp.file.at("header_type"), "UInt64");
  const std::uint64_t points = pack.vertices.size() / 3;
  const std::uint64_t cells = pack.triangle_count();
  EXPECT_EQ(std::stoull(vtp.piece.at("NumberOfPoints")), points);
  EXPECT_EQ(std::stoull(vtp.piece.at("NumberOfPolys")), cells);

  EXPECT_EQ(vtp.array("Points").section, "Points");
  EXPECT_EQ(vtp.array("Points").type, "Float64");
  EXPECT_EQ(vtp.array("Points").components, 3);
  ASSERT_EQ(vtp.count("Points", 8), 3 * points);
  for (std::uint64_t i = 0; i < 3 * points; ++i) ASSERT_EQ(vtp.real("Points", i), pack.vertices[i]) << i;

  EXPECT_EQ(vtp.array("connectivity").section, "Polys");
  EXPECT_EQ(vtp.array("offsets").section, "Polys");
  ASSERT_EQ(vtp.count("connectivity", 8), 3 * cells);
  ASSERT_EQ(vtp.count("offsets", 8), cells);
  for (const char* name : {"grain_id", "type_id"}) {
    EXPECT_EQ(vtp.array(name).section, "CellData");
    EXPECT_EQ(vtp.array(name).type, "Int32");
    ASSERT_EQ(vtp.count(name, 4), cells);
  }
  for (const char* name : {"volume_mm3", "sieve_diameter_mm", "max_diameter_mm"}) {
    EXPECT_EQ(vtp.array(name).section, "CellData");
    EXPECT_EQ(vtp.array(name).type, "Float64");
    ASSERT_EQ(vtp.count(name, 8), cells);
  }
  std::vector<std::pair<std::uint64_t, std::uint64_t>> cell_of;  // (grain, triangle) of each cell
  for (std::uint64_t g = 0; g < pack.grains.size(); ++g)
    for (std::uint64_t t = 0; t < pack.triangles_of(g).size(); ++t) cell_of.emplace_back(g, t);
  ASSERT_EQ(cell_of.size(), cells);
  for (std::uint64_t c = 0; c < cells; ++c) {
    const auto [g, t] = cell_of[c];
    ASSERT_EQ(vtp.integer("grain_id", c, 4), static_cast<std::int64_t>(g));
    ASSERT_EQ(vtp.integer("type_id", c, 4), pack.grains[g].kind);
    ASSERT_EQ(vtp.real("volume_mm3", c), pack.grains[g].volume);
    ASSERT_EQ(vtp.real("sieve_diameter_mm", c), pack.grains[g].sieve_diameter);
    ASSERT_EQ(vtp.real("max_diameter_mm", c), pack.grains[g].max_diameter);
    ASSERT_LT(pack.grains[g].sieve_diameter, pack.grains[g].max_diameter);
    ASSERT_EQ(vtp.integer("offsets", c, 8), static_cast<std::int64_t>(3 * (c + 1)));
    for (int k = 0; k < 3; ++k)
      ASSERT_EQ(vtp.integer("connectivity", 3 * c + k, 8), static_cast<std::int64_t>(pack.grains[g].first_vertex + pack.triangles_of(g)[t][k]));
  }
  // The appended block holds exactly the arrays, end to end.
  std::uint64_t end = 0;
  for (const VtpArray& a : vtp.arrays) end = std::max(end, a.offset + 8 + le(vtp.appended, a.offset, 8));
  EXPECT_EQ(vtp.appended.substr(end), "\n  </AppendedData>\n</VTKFile>\n");
}

TEST(ExportVtp, TypeIdIsTheKindIndex) {
  const Scene scene = test_scene({0, 0, 0}, {2, 2, 2});
  const Pack pack = make_pack(scene, {box_shape({0, 0, 0}, {0.2, 0.2, 0.2}), box_shape({1, 1, 1}, {1.3, 1.2, 1.1})}, {1, 0});
  const TempDir tmp("vtp_kinds");
  const fs::path& dir = tmp.path;
  write_vtp(pack, dir / "two.vtp");
  const Vtp vtp = read_vtp(slurp(dir / "two.vtp"));
  ASSERT_EQ(vtp.count("type_id", 4), 24u);
  for (std::uint64_t c = 0; c < 24; ++c) {
    EXPECT_EQ(vtp.integer("grain_id", c, 4), c < 12 ? 0 : 1);
    EXPECT_EQ(vtp.integer("type_id", c, 4), c < 12 ? 1 : 0);
    EXPECT_NEAR(vtp.real("volume_mm3", c), c < 12 ? 0.008 : 0.3 * 0.2 * 0.1, 1e-15);
  }
}

// ---- Voxels --------------------------------------------------------------------------------------

TEST(ExportVoxels, HeaderAndFilesDescribeTheGrid) {
  // Non-zero origin and a side (0.7 mm) that is not a whole number of 0.2 mm voxels: 4 voxels
  // cover it; 1.0 / 0.2 and 0.6 / 0.2 must give 5 and 3 whatever their rounding.
  const Scene scene = test_scene({-0.5, 0.25, 2.0}, {1.0, 0.6, 0.7});
  const Pack pack = make_pack(scene, {box_shape({-0.3, 0.3, 2.1}, {0.1, 0.7, 2.5})}, {1});
  const TempDir tmp("voxel_header");
  const fs::path& dir = tmp.path;
  VoxelOptions o;
  o.voxel_mm = 0.2;
  o.labels = VoxelOptions::Labels::grain;
  const VoxelResult r = write_voxels(pack, o, dir / "img");
  EXPECT_EQ(r.dims, (std::array<std::uint64_t, 3>{5, 3, 4}));
  EXPECT_EQ(folder_entries(dir), (std::vector<std::string>{"img.mhd", "img.raw", "img_labels.mhd", "img_labels.raw"}));

  const auto h = read_mhd(dir / "img.mhd");
  ASSERT_FALSE(h.empty());
  EXPECT_EQ(h.front(), (std::pair<std::string, std::string>{"ObjectType", "Image"}));
  EXPECT_EQ(h.back(), (std::pair<std::string, std::string>{"ElementDataFile", "img.raw"}));  // last, relative
  EXPECT_EQ(mhd_value(h, "NDims"), "3");
  EXPECT_EQ(mhd_value(h, "BinaryData"), "True");
  EXPECT_EQ(mhd_value(h, "BinaryDataByteOrderMSB"), "False");
  EXPECT_EQ(mhd_value(h, "ElementType"), "MET_UCHAR");
  EXPECT_EQ(numbers(mhd_value(h, "DimSize")), (std::vector<double>{5, 3, 4}));
  EXPECT_EQ(numbers(mhd_value(h, "ElementSpacing")), (std::vector<double>{0.2, 0.2, 0.2}));
  const auto offset = numbers(mhd_value(h, "Offset"));  // centre of the first voxel
  ASSERT_EQ(offset.size(), 3u);
  EXPECT_DOUBLE_EQ(offset[0], -0.4);
  EXPECT_DOUBLE_EQ(offset[1], 0.35);
  EXPECT_DOUBLE_EQ(offset[2], 2.1);
  EXPECT_EQ(slurp(dir / "img.raw").size(), 5u * 3 * 4);

  const auto hl = read_mhd(dir / "img_labels.mhd");
  EXPECT_EQ(mhd_value(hl, "ElementType"), "MET_UINT");
  EXPECT_EQ(hl.back().second, "img_labels.raw");
  EXPECT_EQ(slurp(dir / "img_labels.raw").size(), 4u * 5 * 3 * 4);

  // Centres x -0.4 -0.2 0 0.2 0.4, y 0.35 0.55 0.75, z 2.1 2.3 2.5 2.7: the cube [-0.3, 0.1] x
  // [0.3, 0.7] x [2.1, 2.5] holds x in {-0.2, 0}, y in {0.35, 0.55}, z = 2.3 strictly (z = 2.1
  // and 2.5 lie on its faces); the porosity returned is the image's.
  const Image im = read_image(dir / "img.mhd");
  EXPECT_EQ(im.at(1, 0, 1), 1u);
  EXPECT_EQ(im.at(2, 1, 1), 1u);
  EXPECT_EQ(im.at(0, 0, 1), 0u);
  EXPECT_EQ(im.at(4, 2, 3), 0u);
  EXPECT_DOUBLE_EQ(r.porosity, static_cast<double>(im.count(0)) / 60.0);
}

TEST(ExportVoxels, EveryHeaderUnitIsReadRightByPnextract) {
  // pnextract read the old mm header (ElementSpacing = 0.01, no Unit key) as metres: 1000x too
  // large. Every unit and preset must now give the voxel size and origin in metres, and the header
  // must name the unit and the pore value for a reader.
  const Scene scene = test_scene({-0.5, 0.25, 2.0}, {1.0, 0.6, 0.7});
  const Pack pack = make_pack(scene, {box_shape({-0.3, 0.3, 2.1}, {0.1, 0.7, 2.5})}, {0});
  const TempDir tmp("voxel_units");
  const fs::path& dir = tmp.path;
  struct Case {
    const char* name;
    VoxelOptions options;
    double spacing_in_header;
    const char* unit_name;
    int pore_value;
  };
  std::vector<Case> cases;
  for (double voxel : {0.01, 0.05, 0.2}) {
    VoxelOptions mm, um, m, pnextract, porespy;
    for (VoxelOptions* o : {&mm, &um, &m, &pnextract, &porespy}) o->voxel_mm = voxel;
    um.header_unit = VoxelOptions::HeaderUnit::um;
    m.header_unit = VoxelOptions::HeaderUnit::m;
    apply_voxel_preset(pnextract, VoxelConsumer::pnextract);
    apply_voxel_preset(porespy, VoxelConsumer::porespy);
    cases.push_back({"mm", mm, voxel, "mm", 0});
    cases.push_back({"um", um, voxel * 1000.0, "um", 0});
    cases.push_back({"m", m, voxel / 1000.0, "m", 0});
    cases.push_back({"pnextract", pnextract, voxel * 1000.0, "um", 0});
    cases.push_back({"porespy", porespy, voxel / 1000.0, "m", 1});
  }
  for (const Case& c : cases) {
    SCOPED_TRACE(std::string(c.name) + " at " + std::to_string(c.options.voxel_mm) + " mm");
    const fs::path base = dir / c.name;
    write_voxels(pack, c.options, base);
    const std::string text = slurp(dir / (std::string(c.name) + ".mhd"));
    const PnextractHeader p = read_mhd_as_pnextract(text);
    EXPECT_TRUE(p.unit_key);
    EXPECT_EQ(p.data_file, std::string(c.name) + ".raw");
    EXPECT_EQ(p.dims, (std::array<long, 3>{static_cast<long>(std::ceil(1.0 / c.options.voxel_mm - 1e-9)),
                                           static_cast<long>(std::ceil(0.6 / c.options.voxel_mm - 1e-9)),
                                           static_cast<long>(std::ceil(0.7 / c.options.voxel_mm - 1e-9))}));
    const double origin_mm[3] = {-0.5, 0.25, 2.0};
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(p.spacing_m[a], c.options.voxel_mm * 1e-3, 1e-12 * c.options.voxel_mm);
      EXPECT_NEAR(p.offset_m[a], (origin_mm[a] + 0.5 * c.options.voxel_mm) * 1e-3, 1e-15);
    }
    // MetaIO's view: the spacing in the header's own unit, ElementDataFile last.
    const auto h = read_mhd(dir / (std::string(c.name) + ".mhd"));
    EXPECT_EQ(h.back().first, "ElementDataFile");
    const auto spacing = numbers(mhd_value(h, "ElementSpacing"));
    ASSERT_EQ(spacing.size(), 3u);
    EXPECT_DOUBLE_EQ(spacing[0], c.spacing_in_header);
    // The comment after ElementDataFile names the unit and the values.
    const std::string comment = text.substr(text.find("\n#") + 1);
    EXPECT_NE(comment.find(std::string("in ") + c.unit_name + " (Unit = metres per"), std::string::npos) << comment;
    EXPECT_NE(comment.find(c.pore_value == 0 ? "pore 0, grain 1" : "pore 1, grain 0"), std::string::npos) << comment;
    const Image im = read_image(dir / (std::string(c.name) + ".mhd"));
    EXPECT_GT(im.count(static_cast<std::uint64_t>(c.pore_value)), im.count(1u - c.pore_value));  // mostly pore
  }
  // The reader above reproduces the failure this test guards against: a 0.01 mm header without
  // the Unit key is read as 0.01 m, 1000x too large (and a 0.2 mm one as 0.2 um).
  for (const auto& [voxel, read_as_m] : {std::pair{0.01, 0.01}, std::pair{0.2, 0.2e-6}}) {
    VoxelOptions o;
    o.voxel_mm = voxel;
    write_voxels(pack, o, dir / "old");
    std::string old = slurp(dir / "old.mhd");
    const std::size_t at = old.find("Unit = ");
    ASSERT_NE(at, std::string::npos);
    old.erase(at, old.find('\n', at) - at + 1);
    const PnextractHeader p_old = read_mhd_as_pnextract(old);
    EXPECT_FALSE(p_old.unit_key);
    EXPECT_NEAR(p_old.spacing_m[0], read_as_m, 1e-12 * read_as_m);
  }
}

TEST(ExportVoxels, ExactForACubeBetweenVoxelCentres) {
  // Faces on voxel boundaries, so no centre is on the surface: exactly (0.5 / v)^3 solid voxels.
  const Scene scene = test_scene({0, 0, 0}, {1, 1, 1});
  const Pack pack = make_pack(scene, {box_shape({0.25, 0.125, 0.5}, {0.75, 0.625, 1.0})}, {0});
  const TempDir tmp("voxel_cube");
  const fs::path& dir = tmp.path;
  VoxelOptions o;
  o.voxel_mm = 1.0 / 64;
  const VoxelResult r = write_voxels(pack, o, dir / "cube");
  const Image im = read_image(dir / "cube.mhd");
  EXPECT_EQ(im.count(1), 32u * 32 * 32);
  EXPECT_DOUBLE_EQ(r.porosity, 1.0 - 0.125);
  EXPECT_EQ(im.at(16, 8, 32), 1u);
  EXPECT_EQ(im.at(47, 39, 63), 1u);
  EXPECT_EQ(im.at(15, 8, 32), 0u);
  EXPECT_EQ(im.at(47, 40, 63), 0u);
}

// (b) Rows of voxel centres through vertices and edges of the mesh.
TEST(ExportVoxels, RowsThroughVerticesAndEdgesAreClassifiedRight) {
  const double v = 1.0 / 64;  // centres (i + 0.5) / 64: exact in double, like the shapes below
  const Scene scene = test_scene({0, 0, 0}, {1, 1, 1});
  auto on_row = [&](int i) { return (i + 0.5) * v; };
  VoxelOptions o;
  o.voxel_mm = v;
  const TempDir tmp("voxel_parity");
  const fs::path& dir = tmp.path;

  // Cube with every vertex on a voxel centre: rows run along its edges, through its corners and
  // along the diagonals of its x faces (an edge shared by two triangles).
  {
    const Shape s = box_shape({on_row(10), on_row(12), on_row(14)}, {on_row(40), on_row(42), on_row(44)});
    const Pack pack = make_pack(scene, {s}, {0});
    write_voxels(pack, o, dir / "cube");
    const Image im = read_image(dir / "cube.mhd");
    const int surface = expect_matches_winding(pack, s, v, im);
    EXPECT_GT(surface, 1000);  // the test really has centres on the surface
    EXPECT_EQ(im.at(25, 27, 29), 1u);
    // Every row is empty or the cube's full extent: a lost or doubled crossing would smear.
    for (std::uint64_t k = 0; k < 64; ++k)
      for (std::uint64_t j = 0; j < 64; ++j) {
        std::uint64_t n = 0;
        for (std::uint64_t i = 0; i < 64; ++i) n += im.at(i, j, k);
        ASSERT_TRUE(n == 0 || n == 31) << "row " << j << ", " << k << ": " << n;
        if (n == 31) {
          ASSERT_TRUE(im.at(10, j, k) && im.at(40, j, k));
        }
      }
  }
  // Octahedron: the row through its centre passes through the two apexes, each shared by four
  // triangles that all contain the row point in projection.
  {
    const Shape s = octahedron({on_row(31), on_row(33), on_row(29)}, 20 * v);
    const Pack pack = make_pack(scene, {s}, {0});
    write_voxels(pack, o, dir / "octa");
    const Image im = read_image(dir / "octa.mhd");
    expect_matches_winding(pack, s, v, im);
    for (int i = 12; i <= 50; ++i) EXPECT_EQ(im.at(i, 33, 29), 1u) << i;
    EXPECT_EQ(im.at(10, 33, 29), 0u);
    EXPECT_EQ(im.at(52, 33, 29), 0u);
  }
  // A refined sphere with its vertices snapped onto voxel centres: rows through vertices of
  // valence five and six at every angle, edges through centres, triangles seen edge-on.
  {
    Shape s = sphere(2, {0.5, 0.5, 0.5}, 0.37);
    for (P3& p : s.vertices)
      for (double& x : p) x = on_row(static_cast<int>(std::floor(x / v)));
    const Pack pack = make_pack(scene, {s}, {0});
    write_voxels(pack, o, dir / "snapped");
    const Image im = read_image(dir / "snapped.mhd");
    const int surface = expect_matches_winding(pack, s, v, im);
    EXPECT_GT(surface, 100);
  }
}

// (c) Periodic sides: the image of a grain sticking out of a side fills the other side.
TEST(ExportVoxels, PeriodicImagesFillTheOppositeSides) {
  const double v = 1.0 / 32;
  Scene scene = test_scene({0, 0, 0}, {1, 1, 1});
  scene.sides = SidesMode::periodic;
  const Shape grain = sphere(2, {0.95, 0.5, 0.97}, 0.1713);  // straddles the x and z sides: 4 pieces
  const Pack periodic = make_pack(scene, {grain}, {0});
  Scene closed = scene;
  closed.sides = SidesMode::stop;
  const Pack inside = make_pack(closed, {moved(grain, {-0.5, 0.0, -0.5})}, {0});  // 16 voxels in

  VoxelOptions o;
  o.voxel_mm = v;
  const TempDir tmp("voxel_periodic");
  const fs::path& dir = tmp.path;
  const VoxelResult rp = write_voxels(periodic, o, dir / "periodic");
  const VoxelResult ri = write_voxels(inside, o, dir / "inside");
  const Image ip = read_image(dir / "periodic.mhd"), ii = read_image(dir / "inside.mhd");
  EXPECT_EQ(ip.count(1), ii.count(1));
  EXPECT_GT(ii.count(1), 500u);
  EXPECT_DOUBLE_EQ(rp.porosity, ri.porosity);
  // Voxel for voxel: the periodic image is the inside one rolled by half the box.
  for (std::uint64_t k = 0; k < 32; ++k)
    for (std::uint64_t j = 0; j < 32; ++j)
      for (std::uint64_t i = 0; i < 32; ++i) ASSERT_EQ(ip.at(i, j, k), ii.at((i + 16) % 32, j, (k + 16) % 32)) << i << " " << j << " " << k;
  EXPECT_EQ(ip.at(31, 16, 31), 1u);  // the grain itself
  EXPECT_EQ(ip.at(0, 16, 31), 1u);   // its image across x
  EXPECT_EQ(ip.at(31, 16, 0), 1u);   // across z
  EXPECT_EQ(ip.at(0, 16, 0), 1u);    // across both
  // Without periodic sides only the piece inside the box is there.
  Pack stop = periodic;
  stop.scene.sides = SidesMode::stop;
  write_voxels(stop, o, dir / "stop");
  const Image is = read_image(dir / "stop.mhd");
  EXPECT_EQ(is.at(0, 16, 0), 0u);
  EXPECT_EQ(is.at(31, 16, 31), 1u);
  // And the analysis, which clips exactly, agrees on the solid volume either way.
  const double cell = v * v * v;
  const double with_images = analyze(periodic).grain_volume_mm3, clipped = analyze(stop).grain_volume_mm3;
  EXPECT_NEAR(static_cast<double>(ip.count(1)) * cell, with_images, 0.05 * with_images);
  EXPECT_NEAR(static_cast<double>(is.count(1)) * cell, clipped, 0.05 * clipped);
  EXPECT_LT(clipped, 0.8 * with_images);
}

// (d) Pore value 0 and 1 give complementary images; labels name the grain and its type.
TEST(ExportVoxels, PoreValuesAreComplementsAndLabelsNameGrains) {
  const Scene scene = test_scene({0, 0, 0}, {1, 1, 1});
  const Pack pack = make_pack(
      scene, {sphere(1, {0.25, 0.3, 0.3}, 0.2), sphere(1, {0.7, 0.3, 0.6}, 0.25), sphere(1, {0.4, 0.75, 0.7}, 0.2)}, {1, 0, 1});
  const TempDir tmp("voxel_labels");
  const fs::path& dir = tmp.path;
  VoxelOptions o;
  o.voxel_mm = 0.02;
  o.pore_value = 0;
  o.labels = VoxelOptions::Labels::grain;
  const VoxelResult r0 = write_voxels(pack, o, dir / "p0");
  o.pore_value = 1;
  o.labels = VoxelOptions::Labels::type;
  const VoxelResult r1 = write_voxels(pack, o, dir / "p1");
  EXPECT_DOUBLE_EQ(r0.porosity, r1.porosity);
  const Image a = read_image(dir / "p0.mhd"), b = read_image(dir / "p1.mhd");
  const Image grain = read_image(dir / "p0_labels.mhd"), type = read_image(dir / "p1_labels.mhd");
  ASSERT_EQ(a.data.size(), b.data.size());
  EXPECT_EQ(grain.bytes, 4);
  EXPECT_EQ(type.bytes, 1);
  std::uint64_t solid = 0;
  for (std::size_t i = 0; i < a.data.size(); ++i) {
    ASSERT_EQ(a.data[i] + b.data[i], 1) << i;
    const std::uint64_t g = le(grain.data, 4 * i, 4), t = static_cast<unsigned char>(type.data[i]);
    ASSERT_EQ(g != 0, a.data[i] == 1) << i;  // labelled exactly where solid
    ASSERT_EQ(t, g == 0 ? 0 : pack.grains[g - 1].kind + 1) << i;
    solid += a.data[i];
  }
  EXPECT_DOUBLE_EQ(r0.porosity, 1.0 - static_cast<double>(solid) / static_cast<double>(a.data.size()));
  for (std::size_t g = 0; g < pack.grains.size(); ++g) {
    // The voxel holding the grain's centre, and the grain's share of the image.
    std::uint64_t idx[3];
    for (int k = 0; k < 3; ++k) idx[k] = static_cast<std::uint64_t>(pack.grains[g].cg[k] / o.voxel_mm);
    EXPECT_EQ(grain.at(idx[0], idx[1], idx[2]), g + 1);
    EXPECT_EQ(type.at(idx[0], idx[1], idx[2]), pack.grains[g].kind + 1);
    const double volume = static_cast<double>(grain.count(g + 1)) * std::pow(o.voxel_mm, 3);
    EXPECT_NEAR(volume, pack.grains[g].volume, 0.03 * pack.grains[g].volume) << g;
  }
}

// (e) Bad values are refused before anything is written, with the value in the message.
TEST(ExportVoxels, BadVoxelSizesAreRefusedWithTheValue) {
  const Pack pack = make_pack(test_scene({0, 0, 0}, {3, 3, 3}), {box_shape({1, 1, 1}, {2, 2, 2})}, {0});
  const TempDir tmp("voxel_bad");
  const fs::path& dir = tmp.path;
  auto message = [&](double voxel, std::uint64_t max_voxels = 2'000'000'000ULL, int pore = 0) -> std::string {
    VoxelOptions o;
    o.voxel_mm = voxel;
    o.max_voxels = max_voxels;
    o.pore_value = pore;
    try {
      write_voxels(pack, o, dir / "bad");
    } catch (const InputError& e) {
      return e.what();
    }
    ADD_FAILURE() << "voxel " << voxel << " accepted";
    return "";
  };
  EXPECT_NE(message(0.0).find("got 0"), std::string::npos) << message(0.0);
  EXPECT_NE(message(-1.0).find("got -1"), std::string::npos) << message(-1.0);
  EXPECT_NE(message(std::nan("")).find("got nan"), std::string::npos) << message(std::nan(""));
  EXPECT_NE(message(INFINITY).find("got inf"), std::string::npos) << message(INFINITY);
  // 3 mm at 0.001 mm: 3000^3 = 2.7e10 voxels, over the default limit.
  const std::string big = message(0.001);
  EXPECT_NE(big.find("0.001"), std::string::npos) << big;
  EXPECT_NE(big.find("3000 x 3000 x 3000"), std::string::npos) << big;
  EXPECT_NE(big.find("2000000000"), std::string::npos) << big;
  // A tiny grid over a tiny limit, and a voxel so small the count overflows any integer.
  EXPECT_NE(message(0.5, 215).find("6 x 6 x 6"), std::string::npos) << message(0.5, 215);
  EXPECT_NE(message(1e-300).find("1e-300"), std::string::npos) << message(1e-300);
  EXPECT_NE(message(0.5, 2'000'000'000ULL, 2).find("got 2"), std::string::npos);
  EXPECT_TRUE(folder_entries(dir).empty());
  // Just at the limit is fine.
  VoxelOptions o;
  o.voxel_mm = 0.5;
  o.max_voxels = 216;
  EXPECT_EQ(write_voxels(pack, o, dir / "ok").dims, (std::array<std::uint64_t, 3>{6, 6, 6}));
}

// (a) Voxel porosity converges to the exact porosity of the analysis as the voxel shrinks.
//
// Bound: a voxel can be misclassified only if its cube meets a grain surface, i.e. if its centre
// is within half a voxel diagonal of the surface inside the box, so |error| <= sqrt(3) v S / V
// (S the inner surface, V the box volume). That worst case assumes every cut voxel errs the same
// way; centre sampling is the midpoint rule, whose signed errors cancel along a surface, and the
// measured errors are three to four orders of magnitude smaller. We assert a tenth of the bound at
// each size (0.004 at 0.01 mm for this pack) and that the finest grid beats the coarsest.
TEST(ExportVoxels, PorosityConvergesToTheExactPorosity) {
  const Pack& pack = medium_pack();
  const PackAnalysis exact = analyze(pack);
  ASSERT_GT(exact.grains_in_box, 100u);
  const TempDir tmp("voxel_converge");
  const fs::path& dir = tmp.path;
  const double surface_per_volume = exact.inner_surface_mm2 / exact.bulk_volume_mm3;
  std::vector<double> errors;
  for (double v : {0.04, 0.02, 0.01}) {
    VoxelOptions o;
    o.voxel_mm = v;
    const auto t0 = std::chrono::steady_clock::now();
    const VoxelResult r = write_voxels(pack, o, dir / "pack");
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::uint64_t n = static_cast<std::uint64_t>(std::llround(3.0 / v));
    EXPECT_EQ(r.dims, (std::array<std::uint64_t, 3>{n, n, n}));
    const double error = std::abs(r.porosity - exact.porosity_total);
    errors.push_back(error);
    std::printf("voxel %.2f mm: %llu^3 voxels in %.2f s, porosity %.5f (exact %.5f, error %.1e, bound %.1e)\n", v,
                static_cast<unsigned long long>(n), seconds, r.porosity, exact.porosity_total, error,
                0.1 * std::sqrt(3.0) * v * surface_per_volume);
    EXPECT_LE(error, 0.1 * std::sqrt(3.0) * v * surface_per_volume) << v;
  }
  EXPECT_LT(errors.back(), errors.front());
  EXPECT_LT(errors.back(), 1e-3);
}

TEST(ExportVoxels, SameImageWithOneThreadOrMany) {
  const Pack& pack = medium_pack();
  const TempDir tmp("voxel_threads");
  const fs::path& dir = tmp.path;
  VoxelOptions o;
  o.voxel_mm = 0.03;
  o.labels = VoxelOptions::Labels::grain;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    write_voxels(pack, o, dir / "one");
  }
  write_voxels(pack, o, dir / "many");
  EXPECT_TRUE(slurp(dir / "one.raw") == slurp(dir / "many.raw"));
  EXPECT_TRUE(slurp(dir / "one_labels.raw") == slurp(dir / "many_labels.raw"));
}

// ---- OBJ and VRML --------------------------------------------------------------------------------

// Numbers of a text line after its first `skip` characters, as from_chars reads them (exact for
// the shortest round-trip form).
std::vector<double> numbers_of(const std::string& line, std::size_t skip) {
  std::vector<double> v;
  const char* p = line.data() + skip;
  const char* end = line.data() + line.size();
  while (p < end) {
    while (p < end && (*p == ' ' || *p == ',')) ++p;
    if (p == end) break;
    double x = 0.0;
    const auto r = std::from_chars(p, end, x);
    if (r.ec != std::errc()) break;
    v.push_back(x);
    p = r.ptr;
  }
  return v;
}

// (g) What settle3d run writes (write_viewer_files, both files from one pass, streamed run by
// run) holds every vertex exactly, in grain order, and every face with the right indices: OBJ
// global and 1-based, VRML per grain and 0-based. The pack has several runs of 128 grains, so
// runs written out of order would show.
TEST(ExportViewers, EveryVertexExactAndEveryFaceInGrainOrder) {
  const Pack& pack = medium_pack();
  ASSERT_GT(pack.grains.size(), 2u * 128u);  // three runs
  const TempDir tmp("viewers");
  write_viewer_files(pack, tmp.path / "p.obj", tmp.path / "p.wrl");
  EXPECT_EQ(folder_entries(tmp.path), (std::vector<std::string>{"p.obj", "p.wrl"}));

  std::istringstream obj(slurp(tmp.path / "p.obj"));
  std::vector<double> obj_vertices;
  std::vector<std::array<double, 3>> obj_faces;
  std::size_t objects = 0;
  for (std::string line; std::getline(obj, line);) {
    if (line.rfind("o grain_", 0) == 0) {
      EXPECT_EQ(line, "o grain_" + std::to_string(objects++));
    }
    if (line.rfind("v ", 0) == 0) {
      const std::vector<double> v = numbers_of(line, 2);
      ASSERT_EQ(v.size(), 3u) << line;
      obj_vertices.insert(obj_vertices.end(), v.begin(), v.end());
    }
    if (line.rfind("f ", 0) == 0) {
      const std::vector<double> f = numbers_of(line, 2);
      ASSERT_EQ(f.size(), 3u) << line;
      obj_faces.push_back({f[0], f[1], f[2]});
    }
  }
  EXPECT_EQ(objects, pack.grains.size());
  EXPECT_TRUE(obj_vertices == pack.vertices);  // bit for bit
  std::vector<std::array<double, 3>> want_obj, want_vrml;
  for (std::size_t g = 0; g < pack.grains.size(); ++g)
    for (const auto& t : pack.triangles_of(g)) {
      const double first = double(pack.grains[g].first_vertex) + 1.0;
      want_obj.push_back({first + t[0], first + t[1], first + t[2]});
      want_vrml.push_back({double(t[0]), double(t[1]), double(t[2])});
    }
  EXPECT_TRUE(obj_faces == want_obj);

  std::istringstream wrl(slurp(tmp.path / "p.wrl"));
  std::vector<double> wrl_vertices;
  std::vector<std::array<double, 3>> wrl_faces;
  std::size_t shapes = 0;
  bool in_points = false, in_faces = false;
  for (std::string line; std::getline(wrl, line);) {
    if (line.rfind("DEF grain_", 0) == 0) {
      EXPECT_EQ(line.substr(0, line.find(' ', 4)), "DEF grain_" + std::to_string(shapes++));
    }
    if (line.find("point [") != std::string::npos) { in_points = true; continue; }
    if (line.find("coordIndex [") != std::string::npos) { in_faces = true; continue; }
    if (line.find(']') != std::string::npos) { in_points = in_faces = false; continue; }
    if (in_points) {
      const std::vector<double> v = numbers_of(line, 0);
      ASSERT_EQ(v.size(), 3u) << line;
      wrl_vertices.insert(wrl_vertices.end(), v.begin(), v.end());
    }
    if (in_faces) {
      const std::vector<double> f = numbers_of(line, 0);
      ASSERT_EQ(f.size(), 4u) << line;
      EXPECT_EQ(f[3], -1.0);
      wrl_faces.push_back({f[0], f[1], f[2]});
    }
  }
  EXPECT_EQ(shapes, pack.grains.size());
  EXPECT_TRUE(wrl_vertices == pack.vertices);
  EXPECT_TRUE(wrl_faces == want_vrml);
}

// (h) The two files at once are the bytes the single writers write, whatever the thread count.
TEST(ExportViewers, SameBytesAsTheSingleWritersWithAnyThreadCount) {
  const Pack& pack = medium_pack();
  const TempDir tmp("viewer_threads");
  write_obj(pack, tmp.path / "single.obj");
  write_vrml(pack, tmp.path / "single.wrl");
  const std::string obj = slurp(tmp.path / "single.obj"), wrl = slurp(tmp.path / "single.wrl");
  for (int threads : {1, 3}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    write_viewer_files(pack, tmp.path / "both.obj", tmp.path / "both.wrl");
    EXPECT_TRUE(slurp(tmp.path / "both.obj") == obj) << threads << " threads";
    EXPECT_TRUE(slurp(tmp.path / "both.wrl") == wrl) << threads << " threads";
  }
}

// ---- Atomic writes -------------------------------------------------------------------------------

// (f) Each writer replaces an existing file whole, leaves no temporary file behind, and a refused
// or failed write leaves the old files as they were.
TEST(ExportFiles, WritesReplaceWholeFilesAndLeaveNoTemporaries) {
  const Scene scene = test_scene({0, 0, 0}, {1, 1, 1});
  const Pack pack = make_pack(scene, {sphere(1, {0.3, 0.3, 0.3}, 0.2), sphere(1, {0.7, 0.6, 0.6}, 0.25)}, {0, 1});
  const TempDir tmp("atomic");
  const fs::path& dir = tmp.path;
  const std::string old_content(100000, 'x');  // longer than some of the new files
  for (const char* name : {"p.stl", "p_ascii.stl", "p.vtp", "v.raw", "v.mhd"}) std::ofstream(dir / name) << old_content;

  write_stl(pack, dir / "p.stl");
  write_stl_ascii(pack, dir / "p_ascii.stl");
  write_vtp(pack, dir / "p.vtp");
  VoxelOptions o;
  o.voxel_mm = 0.05;
  write_voxels(pack, o, dir / "v");
  EXPECT_EQ(folder_entries(dir), (std::vector<std::string>{"p.stl", "p.vtp", "p_ascii.stl", "v.mhd", "v.raw"}));
  // Complete new content: the readers above see whole files of the expected sizes.
  EXPECT_EQ(slurp(dir / "p.stl").size(), 84u + 50 * 160);
  const std::string ascii = slurp(dir / "p_ascii.stl");
  EXPECT_EQ(ascii.substr(ascii.size() - 17), "endsolid grain_1\n");
  EXPECT_EQ(read_ascii_stl(ascii).size(), 2u);
  const std::string vtp = slurp(dir / "p.vtp");
  EXPECT_EQ(vtp.substr(vtp.size() - 11), "</VTKFile>\n");
  EXPECT_EQ(read_vtp(vtp).count("grain_id", 4), 160u);
  EXPECT_EQ(slurp(dir / "v.raw").size(), 20u * 20 * 20);
  EXPECT_EQ(read_mhd(dir / "v.mhd").back().first, "ElementDataFile");

  // A refused voxel size touches nothing; a folder that does not exist fails without leftovers.
  const std::string raw = slurp(dir / "v.raw"), mhd = slurp(dir / "v.mhd");
  o.voxel_mm = -0.05;
  EXPECT_THROW(write_voxels(pack, o, dir / "v"), InputError);
  EXPECT_EQ(slurp(dir / "v.raw"), raw);
  EXPECT_EQ(slurp(dir / "v.mhd"), mhd);
  o.voxel_mm = 0.05;
  EXPECT_THROW(write_voxels(pack, o, dir / "missing" / "v"), std::runtime_error);
  EXPECT_THROW(write_stl(pack, dir / "missing" / "p.stl"), std::runtime_error);
  EXPECT_THROW(write_stl_ascii(pack, dir / "missing" / "p.stl"), std::runtime_error);
  EXPECT_THROW(write_vtp(pack, dir / "missing" / "p.vtp"), std::runtime_error);
  EXPECT_THROW(write_viewer_files(pack, dir / "missing" / "p.obj", dir / "missing" / "p.wrl"), std::runtime_error);
  // A target that is a folder (`-o out/`, a folder of that name): refused as the user's mistake
  // before any temporary is made, and the folder is left as it was.
  fs::create_directories(dir / "taken.stl" / "inside");
  EXPECT_THROW(write_stl(pack, dir / "taken.stl"), InputError);
  EXPECT_EQ(folder_entries(dir), (std::vector<std::string>{"p.stl", "p.vtp", "p_ascii.stl", "taken.stl", "v.mhd", "v.raw"}));
  EXPECT_TRUE(fs::is_directory(dir / "taken.stl" / "inside"));
  // The streamed pair: refused before either file is begun, so no half of the pair is written.
  fs::create_directories(dir / "taken.wrl" / "inside");
  EXPECT_THROW(write_viewer_files(pack, dir / "p.obj", dir / "taken.wrl"), InputError);
  EXPECT_EQ(folder_entries(dir),
            (std::vector<std::string>{"p.stl", "p.vtp", "p_ascii.stl", "taken.stl", "taken.wrl", "v.mhd", "v.raw"}));
  // A rename that fails late (a folder of the target's name made after the writer began): the
  // temporary file is removed, the folder left.
  {
    AtomicFileWriter late(dir / "late.stl");
    late.write("solid x\n");
    fs::create_directories(dir / "late.stl" / "inside");
    EXPECT_THROW(late.commit(), std::runtime_error);
  }
  EXPECT_EQ(folder_entries(dir), (std::vector<std::string>{"late.stl", "p.stl", "p.vtp", "p_ascii.stl", "taken.stl",
                                                           "taken.wrl", "v.mhd", "v.raw"}));
  EXPECT_TRUE(fs::is_directory(dir / "late.stl"));
}

// The run's warnings from its figures alone: most dropped grains jammed, most settled grains
// outside the box (with the cause the scene points to), and none at the thresholds' other side.
TEST(RunWarnings, JammedAndOutsideGrainsAtTheirThresholds) {
  Pack p;
  p.scene.sides = SidesMode::wall;
  p.scene.rotation = true;
  p.stats.grains_generated = 100;
  PackAnalysis a;
  a.grains_settled = 60;
  a.grains_in_box = 20;  // 40 of 60 outside: two thirds, not more
  p.stats.removed_jammed = 50;  // half, not more
  EXPECT_TRUE(run_warnings(p, a).empty());
  a.grains_in_box = 19;
  p.stats.removed_jammed = 51;
  const std::vector<std::string> w = run_warnings(p, a);
  ASSERT_EQ(w.size(), 2u);
  EXPECT_NE(w[0].find("41 of the 60 settled grains (68 %) lie entirely outside the box, 19 in it"), std::string::npos) << w[0];
  EXPECT_NE(w[0].find("narrow"), std::string::npos) << w[0];
  EXPECT_NE(w[1].find("51 of the 100 dropped grains (51 %) were removed jammed"), std::string::npos) << w[1];
  p.scene.sides = SidesMode::stop;
  EXPECT_NE(run_warnings(p, a)[0].find("sides = \"stop\""), std::string::npos);
  p.scene.rotation = false;
  EXPECT_NE(run_warnings(p, a)[0].find("translation alone"), std::string::npos);
}

}  // namespace
}  // namespace s3d

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#ifdef __linux__
#include <sys/prctl.h>
#endif
#include <tetgen.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <limits>
#include <map>
#include <stdexcept>
#include <optional>
#include <string>
#include <vector>

#include "atomic_file.h"
#include "contact_cleanup.h"
#include "json_writer.h"
#include "mesh_quality.h"
#include "settle3d/errors.h"
#include "settle3d/mesh.h"
#include "tetgen_log.h"
#include "text_format.h"
#include "window_clip.h"

namespace s3d {
namespace {

// p: the input is a PLC (the cleaned grain surfaces and the box).
// Y: no Steiner points on the boundary, so every grain surface and contact face is meshed exactly
//    as cleaned: each region's tetrahedra fill exactly its surface (the volume check), and the
//    thin pore wedges at the contacts are not refined into millions of tiny tetrahedra (without
//    Y, q splits the facets there: ~10x the tetrahedra and ~15x the time on a 485-grain pack).
// q1.414: radius-edge ratio bound for the interior (TetGen's recommended value); with Y it can
//    only add interior points, and it removes the long flat tetrahedra a bare Delaunay mesh of
//    the box leaves between far-apart surface nodes.
// A: region attributes (grain id + 1, pore 0). Q: quiet.
constexpr char kDefaultSwitches[] = "pq1.414YAQ";
// The fallback when -Y fails (TetGen 1.5 asserts in segment recovery on some cleaned packs, e.g.
// the 27,902-grain silt model, docs/analysis.md): Steiner points allowed on the boundary, no
// quality refinement (with -q and without -Y, TetGen refines the thin pore wedges at the
// contacts for minutes: more than 120 s on a 1 mm silt window that -pAQ meshes in seconds), and
// a coplanarity tolerance of 1e-12 instead of 1e-8 (with 1e-8 TetGen stops on the whole silt
// model with "a too small input feature": merged contacts leave features of 1e-7 of the box).
constexpr char kFallbackSwitches[] = "pAQT1e-12";
constexpr double kTetgenTolerance = 1e-8;  // TetGen 1.5's default -T, relative to the bounding box

// Characters the appended switches may contain: TetGen's quality, volume, optimisation,
// tolerance and verbosity switches and their numbers. Those that would change what we read back
// (-r, -d, -c, -N, -E, -I, -o2, -w, -v, -m, -i, -s, -k, -g ...) are refused, and so is -X
// (inexact arithmetic), which can only make a run less robust.
constexpr char kAllowedSwitchChars[] = "0123456789.+-/epqaAYQVOSTMCDfnBFJ";

// The default merge radius is 2 % of the smallest grain's sieve diameter (MeshOptions); more than
// 10 % of it would reshape the small grains, not clean up contacts.
constexpr double kDefaultRadiusFraction = 0.02;
constexpr double kMaxRadiusFraction = 0.10;
// The default radius and, when the clean-up with it fails, the others tried (x the default).
constexpr double kDefaultRadiusFactors[] = {1.0, 0.75, 1.5, 0.5};

std::string tetgen_message(int code) {
  switch (code) {
    case 1: return "TetGen ran out of memory";
    case 2: return "TetGen hit an internal error";
    case 3: return "TetGen found intersecting facets (grain surfaces cross each other)";
    case 4: return "TetGen found a too small input feature";
    case 5: return "TetGen found two facets too close to each other";
    case 10: return "TetGen refused its input";
    default: return "TetGen failed with code " + std::to_string(code);
  }
}

// TetGen 1.5 reports an error by throwing an int from terminatetetgen(), which first frees the
// mesh's memory but leaves the pointers to it set; tetrahedralize()'s own mesh object frees them
// again while the exception unwinds and the process dies of a double free. So the steps of
// tetrahedralize() (TetGen 1.5.0, main_cxx) that a PLC run with our switches takes are run here,
// on a mesh whose pointers are cleared when such an error arrives.
void forget_freed_memory(tetgenmesh& m) {
  m.bgm = nullptr;
  m.points = nullptr;
  m.tetrahedrons = nullptr;
  m.subfaces = nullptr;
  m.tet2segpool = nullptr;
  m.flippool = nullptr;
  m.cavetetlist = nullptr;
  m.caveshlist = nullptr;
  m.subsegstack = nullptr;
  m.idx2facetlist = nullptr;
  m.segmentendpointslist = nullptr;
  m.highordertable = nullptr;
}

void run_tetgen(tetgenbehavior& b, tetgenio& in, tetgenio& out) {
  tetgenmesh m;
  try {
    m.b = &b;
    m.in = &in;
    m.addin = nullptr;
    m.initializepools();
    m.transfernodes();
    exactinit(b.verbose, b.noexact, b.nostaticfilter, m.xmax - m.xmin, m.ymax - m.ymin,
              m.zmax - m.zmin);
    clock_t t = 0;
    m.incrementaldelaunay(t);
    m.meshsurface();
    if (b.nobisect) {
      m.recoverboundary(t);
    } else {
      m.constraineddelaunay(t);
    }
    m.carveholes();
    if (b.nobisect) {
      if (m.subvertstack->objects > 0l) m.suppresssteinerpoints();
      m.recoverdelaunay();
    }
    if (b.quality) m.delaunayrefinement();
    if (b.optlevel > 0) m.optimizemesh();
    if (!b.nojettison && (m.dupverts > 0 || m.unuverts > 0)) m.jettisonnodes();
    out.firstnumber = in.firstnumber;
    out.mesh_dim = in.mesh_dim;
    m.outnodes(&out);
    m.outelements(&out);
  } catch (int code) {
    forget_freed_memory(m);
    throw std::runtime_error("mesh: " + tetgen_message(code));
  }
}

// TetGen's result, as plain arrays.
struct TetMesh {
  std::vector<double> points;  // x, y, z
  std::vector<int> tets;       // 4 node indices (from 0) per tetrahedron
  std::vector<double> region;  // region attribute per tetrahedron
};

TetMesh tetrahedralize_here(const std::string& switches, tetgenio& in) {
  tetgenbehavior b;
  std::vector<char> buffer(switches.begin(), switches.end());
  buffer.push_back('\0');
  b.parse_commandline(buffer.data());
  tetgenio out;
  run_tetgen(b, in, out);
  if (out.numberoftetrahedra <= 0 || out.numberofcorners < 4 || out.numberoftetrahedronattributes < 1)
    throw std::runtime_error("mesh: TetGen returned no tetrahedra");
  TetMesh mesh;
  mesh.points.assign(out.pointlist, out.pointlist + 3 * static_cast<std::size_t>(out.numberofpoints));
  const auto n = static_cast<std::size_t>(out.numberoftetrahedra);
  const auto corners = static_cast<std::size_t>(out.numberofcorners);
  const auto attrs = static_cast<std::size_t>(out.numberoftetrahedronattributes);
  for (std::size_t t = 0; t < n; ++t) {
    for (std::size_t k = 0; k < 4; ++k) mesh.tets.push_back(out.tetrahedronlist[t * corners + k]);
    mesh.region.push_back(out.tetrahedronattributelist[t * attrs + attrs - 1]);  // -A's is last
  }
  return mesh;
}

bool write_all(int fd, const void* data, std::size_t size) {
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::write(fd, p, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

template <class T>
bool take(const std::vector<char>& data, std::size_t& at, T* out, std::size_t count) {
  if (data.size() - at < count * sizeof(T)) return false;
  std::memcpy(out, data.data() + at, count * sizeof(T));
  at += count * sizeof(T);
  return true;
}

// What TetGen printed in the child (its stdout and stderr, captured in an unnamed temporary
// file), cut to its last lines that say something (tetgen_log.h), for the message of a failed
// attempt; a successful run's output is dropped, so none of it reaches the user's terminal.
std::string tetgen_said(std::FILE* log) {
  if (!log) return {};
  std::fflush(log);
  const int fd = ::fileno(log);
  const off_t size = ::lseek(fd, 0, SEEK_END);
  if (size <= 0) return {};
  const off_t keep = std::min<off_t>(size, 1 << 14);  // the end is what explains the failure
  std::string text(static_cast<std::size_t>(keep), '\0');
  if (::pread(fd, text.data(), text.size(), size - keep) != keep) return {};
  return tetgen_last_lines(text);
}

// TetGen runs in a child process: besides the errors it reports (handled in run_tetgen), TetGen
// 1.5 stops on some failures with assert() (seen in boundary recovery on intricate contacts),
// which would abort the caller; a child that dies is an error like the others. The child sends
// its result through a pipe (status, then the arrays or the message); what TetGen prints goes to
// a temporary file, whose last lines join the message of a failed attempt (tetgen_said), leaving
// the caller's stdout and stderr alone. Without fork or pipe, TetGen runs here.
//
// TetGen's quality refinement can run on for hours around a tiny feature; after time_limit_s
// (> 0) the child is killed and that is an error like the others. The child also dies with its
// parent (Linux), so an interrupted `mesh` leaves no TetGen behind.
// TetGen stopped at its time limit: an attempt that failed like the others, but one the other
// merge radii would repeat (the quality refinement works on the same features).
struct TetgenTimeout : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string said(std::FILE* log) {
  const std::string s = tetgen_said(log);
  return s.empty() ? s : " (TetGen: " + s + ")";
}

TetMesh tetrahedralize_isolated(const std::string& switches, tetgenio& in, double time_limit_s) {
  int fds[2];
  if (::pipe(fds) != 0) return tetrahedralize_here(switches, in);
  std::fflush(nullptr);
  struct LogFile {
    std::FILE* f = std::tmpfile();
    ~LogFile() {
      if (f) std::fclose(f);
    }
  } log;
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    return tetrahedralize_here(switches, in);
  }
  if (pid == 0) {
#ifdef __linux__
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
#endif
    ::close(fds[0]);
    const int sink = log.f ? ::fileno(log.f) : ::open("/dev/null", O_WRONLY);
    ::dup2(sink, STDOUT_FILENO);
    ::dup2(sink, STDERR_FILENO);
    // Line by line, so that a child killed at the time limit or by an assert leaves its last lines.
    std::setvbuf(stdout, nullptr, _IOLBF, 0);
    std::int64_t status = 0;
    std::string message;
    TetMesh mesh;
    try {
      mesh = tetrahedralize_here(switches, in);
    } catch (const std::exception& e) {
      status = 1;
      message = e.what();
    }
    bool ok = write_all(fds[1], &status, sizeof status);
    if (status == 0) {
      const std::uint64_t sizes[3] = {mesh.points.size(), mesh.tets.size(), mesh.region.size()};
      ok = ok && write_all(fds[1], sizes, sizeof sizes) &&
           write_all(fds[1], mesh.points.data(), mesh.points.size() * sizeof(double)) &&
           write_all(fds[1], mesh.tets.data(), mesh.tets.size() * sizeof(int)) &&
           write_all(fds[1], mesh.region.data(), mesh.region.size() * sizeof(double));
    } else {
      const std::uint64_t size = message.size();
      ok = ok && write_all(fds[1], &size, sizeof size) && write_all(fds[1], message.data(), message.size());
    }
    std::fflush(nullptr);
    ::_exit(ok ? 0 : 1);
  }
  ::close(fds[1]);
  std::vector<char> data;
  char chunk[1 << 16];
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(time_limit_s);
  for (;;) {
    if (time_limit_s > 0.0) {
      const double left = std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
      pollfd p{fds[0], POLLIN, 0};
      const int ready = left > 0.0 ? ::poll(&p, 1, static_cast<int>(std::min(left * 1000.0, 6e4)) + 1) : 0;
      if (ready < 0 && errno == EINTR) continue;
      if (ready == 0) {
        if (left > 0.0) continue;  // a minute's slice passed; not yet the limit
        ::kill(pid, SIGKILL);
        while (::waitpid(pid, nullptr, 0) < 0 && errno == EINTR) {
        }
        ::close(fds[0]);
        char limit[32];
        std::snprintf(limit, sizeof limit, "%g", time_limit_s);
        throw TetgenTimeout(std::string("mesh: TetGen did not finish within ") + limit +
                                 " s and was stopped (--tetgen-time-limit)" + said(log.f));
      }
    }
    const ssize_t n = ::read(fds[0], chunk, sizeof chunk);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    data.insert(data.end(), chunk, chunk + n);
  }
  ::close(fds[0]);
  int wstatus = 0;
  while (::waitpid(pid, &wstatus, 0) < 0 && errno == EINTR) {
  }
  if (WIFSIGNALED(wstatus))
    throw std::runtime_error("mesh: TetGen crashed (signal " + std::to_string(WTERMSIG(wstatus)) +
                             ": a failed internal check)" + said(log.f));
  std::size_t at = 0;
  std::int64_t status = -1;
  if (!WIFEXITED(wstatus) || WEXITSTATUS(wstatus) != 0 || !take(data, at, &status, 1))
    throw std::runtime_error("mesh: TetGen ended without a result" + said(log.f));
  if (status != 0) {
    std::uint64_t size = 0;
    std::string message = "mesh: TetGen failed";
    if (take(data, at, &size, 1) && data.size() - at == size) message.assign(data.data() + at, size);
    throw std::runtime_error(message + said(log.f));
  }
  std::uint64_t sizes[3] = {};
  TetMesh mesh;
  bool ok = take(data, at, sizes, 3);
  if (ok) {
    mesh.points.resize(sizes[0]);
    mesh.tets.resize(sizes[1]);
    mesh.region.resize(sizes[2]);
    ok = take(data, at, mesh.points.data(), sizes[0]) && take(data, at, mesh.tets.data(), sizes[1]) &&
         take(data, at, mesh.region.data(), sizes[2]) && at == data.size();
  }
  if (!ok) throw std::runtime_error("mesh: TetGen's result arrived incomplete");
  return mesh;
}

std::string format_mm(double mm);

std::string tetgen_switches(const std::string& extra, bool exact_boundary = true) {
  for (char c : extra)
    if (std::string_view(kAllowedSwitchChars).find(c) == std::string_view::npos)
      throw InputError("mesh: TetGen switches \"" + extra + "\": '" + std::string(1, c) +
                       "' is not allowed (allowed: quality, volume, optimisation, tolerance and "
                       "verbosity switches, e.g. \"a0.001\" or \"q1.2/15\")");
  std::string all = (exact_boundary ? kDefaultSwitches : kFallbackSwitches) + extra;
  tetgenbehavior b;
  std::vector<char> buffer(all.begin(), all.end());
  buffer.push_back('\0');
  if (!b.parse_commandline(buffer.data()) || b.order != 1 || b.refine || b.diagnose || b.convex)
    throw InputError("mesh: TetGen switches \"" + extra + "\" are not valid here");
  // A bound no mesh can meet: TetGen would refine until its time limit, attempt after attempt.
  // A regular tetrahedron's radius-edge ratio is sqrt(6)/4 = 0.61, a region bounded by grain
  // surfaces cannot be filled with regular tetrahedra, and TetGen's refinement is proven to end
  // only for bounds of 2 or more; below 1 is refused.
  if (b.quality && b.minratio < 1.0)
    throw InputError("mesh: TetGen switches \"" + extra + "\": a radius-edge ratio bound of " + format_mm(b.minratio) +
                     " cannot be met (a regular tetrahedron has 0.61, and no mesh of a pack is all regular "
                     "tetrahedra); give 1 or more, e.g. q1.2");
  return all;
}

std::string format_relative(double r) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%+.2e", r);
  return buf;
}

std::string format_mm(double mm) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", mm);
  return text;
}

// Volume of tetrahedron a, b, c, d, (b - a) x (c - a) . (d - a) / 6, positive for TetGen's
// output order (and VTK's). Evaluated with TetGen's exact orientation predicate (set up by the
// run), whose sign is right even for the flattest sliver (where the plain formula in doubles can
// round to zero or below: flat faces of mica give some). Shewchuk's orient3d is the determinant
// of a - d, b - d, c - d, which is -6 times this volume.
double tet_volume(REAL* a, REAL* b, REAL* c, REAL* d) { return -orient3d(a, b, c, d) / 6.0; }

// The PLC exactly as TetGen receives it, as a TetGen .poly file (numbered from 1): nodes,
// facets with their markers (grain id + 1 for a grain's faces, a contact face under one of its
// two grains; -1 for the box), no holes, a region point per grain (attribute grain id + 1) and
// one in the pore (attribute 0). Numbers in shortest round-trip form, so TetGen reads the same
// doubles.
std::string poly_text(const tetgenio& in, double radius, const std::string& switches) {
  std::string out =
      "# settle3d pack as a TetGen PLC, contacts cleaned up (merge radius " + format_mm(radius) +
      " mm), the box around it as 6 facets (marker -1); grain facets marked grain id + 1; units mm, y up.\n"
      "# Mesh it as settle3d did: tetgen -" + switches + " pack.poly (region attribute: 0 pore, grain id + 1)\n";
  out += "# Part 1 - nodes: <count> <dimension> <attributes> <boundary markers>\n";
  append_number(out, static_cast<unsigned long long>(in.numberofpoints));
  out += " 3 0 0\n";
  for (int i = 0; i < in.numberofpoints; ++i) {
    append_number(out, static_cast<unsigned long long>(i + 1));
    for (int k = 0; k < 3; ++k) {
      out += ' ';
      append_number(out, in.pointlist[3 * i + k]);
    }
    out += '\n';
  }
  out += "# Part 2 - facets: <count> <boundary markers>; each: <polygons> <holes> <marker>, then the polygon\n";
  append_number(out, static_cast<unsigned long long>(in.numberoffacets));
  out += " 1\n";
  for (int i = 0; i < in.numberoffacets; ++i) {
    const tetgenio::facet& f = in.facetlist[i];
    const tetgenio::polygon& poly = f.polygonlist[0];
    out += "1 0 ";
    out += std::to_string(in.facetmarkerlist[i]);
    out += '\n';
    append_number(out, static_cast<unsigned long long>(poly.numberofvertices));
    for (int k = 0; k < poly.numberofvertices; ++k) {
      out += ' ';
      append_number(out, static_cast<unsigned long long>(poly.vertexlist[k] + 1));
    }
    out += '\n';
  }
  out += "# Part 3 - holes\n0\n";
  out += "# Part 4 - regions: <id> <x> <y> <z> <attribute> <max volume>\n";
  append_number(out, static_cast<unsigned long long>(in.numberofregions));
  out += '\n';
  for (int r = 0; r < in.numberofregions; ++r) {
    append_number(out, static_cast<unsigned long long>(r + 1));
    for (int k = 0; k < 4; ++k) {
      out += ' ';
      append_number(out, in.regionlist[5 * r + k]);
    }
    out += " -1\n";
  }
  return out;
}

std::string mesh_json(const MeshResult& r) {
  JsonWriter j;
  j.begin_object();
  j.key("nodes").value(static_cast<unsigned long long>(r.nodes));
  j.key("tetrahedra").value(static_cast<unsigned long long>(r.tetrahedra));
  j.key("merge_radius_mm").value(r.merge_radius_mm);
  j.key("merged_nodes").value(static_cast<unsigned long long>(r.merged_nodes));
  j.key("tetgen_switches").value(r.switches);
  j.key("failed_attempts").begin_array();  // the merge radii and switches tried before, and why they failed
  for (const std::string& f : r.failed_attempts) j.value(f);
  j.end_array();
  j.key("boundary_steiner").value(r.boundary_steiner);
  j.key("steiner_points").value(static_cast<unsigned long long>(r.steiner_points));
  j.key("max_region_volume_error_rel").value(r.max_region_volume_error_rel);
  j.key("pore_volume_mm3").value(r.pore_volume_mm3);
  j.key("min_tet_volume_mm3").value(r.min_tet_volume_mm3);
  if (r.window_volume_mm3 > 0.0) {
    j.key("window").begin_object();
    j.key("volume_mm3").value(r.window_volume_mm3);
    j.key("grains_meshed").value(static_cast<unsigned long long>(r.window_grains));
    j.key("cut_faces").value(static_cast<unsigned long long>(r.window_cut_faces));
    j.key("cut_area_mm2").value(r.window_cut_area_mm2);
    j.key("snap_mm").value(r.window_snap_mm);
    j.end_object();
  }
  const MeshQuality& q = r.quality;
  j.key("quality").begin_object();
  j.key("radius_ratio_definition").value("circumradius / (3 inradius), 1 = regular tetrahedron");
  j.key("radius_ratio_median").value(q.radius_ratio_median);
  j.key("radius_ratio_max").value(q.radius_ratio_max);
  j.key("radius_ratio_above_1000").value(static_cast<unsigned long long>(q.above_ratio_1000));
  j.key("min_dihedral_deg").value(q.min_dihedral_deg);
  j.key("max_dihedral_deg").value(q.max_dihedral_deg);
  j.key("min_dihedral_below_5deg").value(static_cast<unsigned long long>(q.below_dihedral_5deg));
  const auto histogram = [&](const char* name, const std::vector<double>& edges, const std::vector<std::size_t>& counts) {
    j.key(name).begin_array();
    for (std::size_t k = 0; k < counts.size(); ++k) {
      j.begin_object();
      j.key("from").value(edges[k]);
      if (k + 1 < edges.size()) j.key("to").value(edges[k + 1]);
      j.key("tetrahedra").value(static_cast<unsigned long long>(counts[k]));
      j.end_object();
    }
    j.end_array();
  };
  histogram("radius_ratio_histogram", q.radius_ratio_edges, q.radius_ratio_counts);
  histogram("min_dihedral_histogram_deg", q.min_dihedral_edges, q.min_dihedral_counts);
  j.end_object();
  j.end_object();
  return j.str();
}

// One attempt: clean up with this radius, tetrahedralise, check, write. Throws
// std::runtime_error when TetGen fails or its regions do not match the grains.
// Where an attempt writes: the mesh files into `dir`, or, for `export --format poly`, only the
// PLC TetGen meshed, to `poly_only`.
struct MeshOutput {
  std::filesystem::path dir, poly_only;
  std::vector<std::string> earlier_failures;  // the attempts before this one, for mesh.json
};

// Meshing a window: the sub-pack of the grains that reach into it, their ids in the whole pack.
struct WindowCut {
  std::array<double, 6> box;
  std::vector<std::uint32_t> original_id;
  std::size_t pack_grains = 0;
};

// The window's boundary and region-interface faces of a clipped mesh, as TetGen .face text.
std::string window_faces(const TetSoup& m, std::size_t& cut_faces, double& cut_area) {
  std::map<std::array<int, 3>, std::pair<int, int>> faces;  // sorted nodes -> (tet, other tet or -1)
  static const int tf[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  for (std::size_t t = 0; t < m.region.size(); ++t)
    for (const auto& f : tf) {
      std::array<int, 3> key{m.tets[4 * t + f[0]], m.tets[4 * t + f[1]], m.tets[4 * t + f[2]]};
      std::sort(key.begin(), key.end());
      auto [it, fresh] = faces.try_emplace(key, static_cast<int>(t), -1);
      if (!fresh) it->second.second = static_cast<int>(t);
    }
  std::string rows;
  std::size_t count = 0;
  cut_faces = 0;
  cut_area = 0.0;
  for (const auto& [key, tets] : faces) {
    const int r0 = m.region[static_cast<std::size_t>(tets.first)];
    int marker;
    if (tets.second < 0) {
      marker = r0 > 0 ? -2 : -1;
      if (r0 > 0) {
        const double* a = m.points.data() + 3 * key[0];
        const double* b = m.points.data() + 3 * key[1];
        const double* c = m.points.data() + 3 * key[2];
        const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
        cut_area += 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        ++cut_faces;
      }
    } else {
      const int r1 = m.region[static_cast<std::size_t>(tets.second)];
      if (r0 == r1) continue;
      marker = r0 == 0 ? r1 : r1 == 0 ? r0 : std::min(r0, r1);
    }
    ++count;
    append_number(rows, static_cast<unsigned long long>(count));
    for (int k : key) {
      rows += ' ';
      append_number(rows, static_cast<unsigned long long>(k + 1));
    }
    rows += ' ';
    if (marker < 0) rows += '-';
    append_number(rows, static_cast<unsigned long long>(marker < 0 ? -marker : marker));
    rows += '\n';
  }
  std::string out = "# settle3d window mesh: boundary faces (marker -1 window pore, -2 grain cut by the window) and\n"
                    "# faces between regions (marker grain id + 1; of the lower id between two grains)\n";
  append_number(out, static_cast<unsigned long long>(count));
  out += " 1\n" + rows;
  return out;
}

MeshResult mesh_with_radius(const Pack& pack, double radius, const std::string& switches, const MeshOutput& output,
                            const MeshOptions& options, const WindowCut* window) {
  auto stage = [&](const std::string& what) {
    if (options.progress) options.progress(what);
  };
  stage("cleaning up the contacts of " + std::to_string(pack.grains.size()) + " grains (merge radius " +
        format_mm(radius) + " mm)");
  const CleanSurfaces clean = clean_contacts(pack, radius);
  if (clean.faces.empty()) throw std::runtime_error("mesh: the contact clean-up left no surfaces");
  const std::size_t n_grains = pack.grains.size();

  // The box: the pack's bounds plus a quarter of the largest sieve diameter, so that the pore
  // space around the outer grains is meshed too and no grain touches the box.
  Vec3 lo = clean.nodes[0], hi = clean.nodes[0];
  double largest = 0.0;
  for (const Vec3& p : clean.nodes) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  for (const PackGrain& g : pack.grains) largest = std::max(largest, g.sieve_diameter);
  const double margin = 0.25 * largest;
  lo = lo - Vec3{margin, margin, margin};
  hi = hi + Vec3{margin, margin, margin};
  if (window) {  // the meshed box must hold the whole window, also where no grain reaches
    lo = {std::min(lo.x, window->box[0] - margin), std::min(lo.y, window->box[2] - margin),
          std::min(lo.z, window->box[4] - margin)};
    hi = {std::max(hi.x, window->box[1] + margin), std::max(hi.y, window->box[3] + margin),
          std::max(hi.z, window->box[5] + margin)};
  }

  tetgenio in;
  in.firstnumber = 0;
  const std::size_t n_nodes = clean.nodes.size();
  in.numberofpoints = static_cast<int>(n_nodes + 8);
  in.pointlist = new REAL[3 * (n_nodes + 8)];
  for (std::size_t i = 0; i < n_nodes; ++i) {
    in.pointlist[3 * i] = clean.nodes[i].x;
    in.pointlist[3 * i + 1] = clean.nodes[i].y;
    in.pointlist[3 * i + 2] = clean.nodes[i].z;
  }
  for (int c = 0; c < 8; ++c) {
    REAL* p = in.pointlist + 3 * (n_nodes + static_cast<std::size_t>(c));
    p[0] = (c & 1) ? hi.x : lo.x;
    p[1] = (c & 2) ? hi.y : lo.y;
    p[2] = (c & 4) ? hi.z : lo.z;
  }
  const std::size_t n_faces = clean.faces.size();
  in.numberoffacets = static_cast<int>(n_faces + 6);
  in.facetlist = new tetgenio::facet[n_faces + 6];
  in.facetmarkerlist = new int[n_faces + 6];
  auto set_facet = [&](std::size_t i, std::initializer_list<int> nodes, int marker) {
    tetgenio::facet& f = in.facetlist[i];
    f.numberofpolygons = 1;
    f.polygonlist = new tetgenio::polygon[1];
    f.numberofholes = 0;
    f.holelist = nullptr;
    f.polygonlist[0].numberofvertices = static_cast<int>(nodes.size());
    f.polygonlist[0].vertexlist = new int[nodes.size()];
    std::copy(nodes.begin(), nodes.end(), f.polygonlist[0].vertexlist);
    in.facetmarkerlist[i] = marker;
  };
  // Facet markers: the grain inside + 1 (so TetGen merges coplanar neighbours of one grain only),
  // the box -1.
  for (std::size_t i = 0; i < n_faces; ++i) {
    const SurfaceFace& f = clean.faces[i];
    set_facet(i, {static_cast<int>(f.v[0]), static_cast<int>(f.v[1]), static_cast<int>(f.v[2])},
              f.inner + 1);
  }
  const int b = static_cast<int>(n_nodes);
  const int box[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (int q = 0; q < 6; ++q)
    set_facet(n_faces + static_cast<std::size_t>(q),
              {b + box[q][0], b + box[q][1], b + box[q][2], b + box[q][3]}, -1);

  // Regions: a point inside each grain (attribute grain id + 1) and one in the margin (pore, 0).
  in.numberofregions = static_cast<int>(n_grains + 1);
  in.regionlist = new REAL[5 * (n_grains + 1)];
  for (std::size_t g = 0; g < n_grains; ++g) {
    const auto& c = pack.grains[g].cg;
    const Vec3 p = interior_point(clean, static_cast<std::int32_t>(g), Vec3{c[0], c[1], c[2]});
    REAL* r = in.regionlist + 5 * g;
    r[0] = p.x;
    r[1] = p.y;
    r[2] = p.z;
    r[3] = static_cast<REAL>(g + 1);
    r[4] = -1.0;
  }
  {
    REAL* r = in.regionlist + 5 * n_grains;
    r[0] = lo.x + 0.5 * margin;
    r[1] = lo.y + 0.5 * margin;
    r[2] = lo.z + 0.5 * margin;
    r[3] = 0.0;
    r[4] = -1.0;
  }

  const std::string poly = poly_text(in, radius, switches);

  stage("TetGen -" + switches + ": " + std::to_string(clean.faces.size()) + " faces, " +
        std::to_string(clean.nodes.size()) + " nodes");
  TetMesh mesh;
  try {
    mesh = tetrahedralize_isolated(switches, in, options.tetgen_time_limit_s);
  } catch (const std::runtime_error& e) {
    std::string what = e.what();
    if (clean.unresolved_contacts > 0)
      what += " (" + std::to_string(clean.unresolved_contacts) +
              " pairs of touching grains could not be cleaned up; a larger merge radius may help)";
    // Keep what TetGen was given, so that the spot can be found (`tetgen -d` lists the facets
    // that intersect) without meshing the whole pack again. Best effort: a PLC that cannot be
    // written leaves TetGen's message as it is.
    if (!output.dir.empty()) {
      char name[64];
      std::snprintf(name, sizeof name, "failed_plc_%.4g.poly", radius);
      try {
        std::filesystem::create_directories(output.dir);
        write_file_atomically(output.dir / name, poly);
        what += "; the PLC it was given: " + (output.dir / name).string() + " (tetgen -d lists intersecting facets)";
      } catch (const std::exception&) {
      }
    }
    if (dynamic_cast<const TetgenTimeout*>(&e)) throw TetgenTimeout(what);
    throw std::runtime_error(what);
  }

  stage("checking " + std::to_string(mesh.region.size()) + " tetrahedra and writing the files");
  // Read the result. Region attributes above the grains' are pore pockets that no region point
  // reached (enclosed by grains): pore too. The exact predicate is set up for the box here too
  // (TetGen ran in another process).
  exactinit(0, 0, 0, hi.x - lo.x, hi.y - lo.y, hi.z - lo.z);
  MeshResult result;
  result.merge_radius_mm = radius;
  result.merged_nodes = clean.moved_nodes;
  result.nodes = mesh.points.size() / 3;
  result.tetrahedra = mesh.region.size();
  result.region_volume_mm3.assign(n_grains, 0.0);
  result.min_tet_volume_mm3 = std::numeric_limits<double>::infinity();
  std::vector<int> region(result.tetrahedra);
  for (std::size_t t = 0; t < result.tetrahedra; ++t) {
    const int* v = mesh.tets.data() + 4 * t;
    double* p = mesh.points.data();
    const double vol = tet_volume(p + 3 * v[0], p + 3 * v[1], p + 3 * v[2], p + 3 * v[3]);
    if (!(vol > 0.0)) throw std::runtime_error("mesh: TetGen returned a tetrahedron without volume");
    const auto attr = static_cast<long long>(std::llround(mesh.region[t]));
    region[t] = (attr >= 1 && attr <= static_cast<long long>(n_grains)) ? static_cast<int>(attr) : 0;
    if (region[t] == 0) {
      result.pore_volume_mm3 += vol;
    } else {
      result.region_volume_mm3[static_cast<std::size_t>(region[t] - 1)] += vol;
    }
    result.min_tet_volume_mm3 = std::min(result.min_tet_volume_mm3, vol);
  }

  // TetGen does not always notice facets that cross (grains overlapping by more than the clean-up
  // can mend): it may mesh them anyway, giving a region what belongs to its neighbour. So each
  // region must fill exactly its grain's cleaned surface (up to rounding), else nothing is written.
  // Without -Y TetGen places Steiner points on the surfaces to within its tolerance (-T, 1e-8 of
  // the bounding box), which moves a surface by that much: the bound then allows a layer that
  // thick (ten times, for the points' spread) over the grain's area, beside the rounding bound.
  const bool steiner = switches.find('Y') == std::string::npos;
  const double diagonal = kern::norm(hi - lo);
  double grains_volume = 0.0, steiner_allowance = 0.0;
  std::string mismatched;
  std::size_t n_mismatched = 0;
  for (std::size_t g = 0; g < n_grains; ++g) {
    const double expected = clean.grain_volume[g];
    grains_volume += expected;
    const double layer = steiner ? 10.0 * kTetgenTolerance * diagonal * pack.grains[g].area : 0.0;
    steiner_allowance += layer;
    const double error = std::abs(result.region_volume_mm3[g] - expected);
    result.max_region_volume_error_rel = std::max(result.max_region_volume_error_rel, error / expected);
    if (error <= std::max(1e-6 * expected, layer)) continue;
    if (++n_mismatched <= 4) {
      const auto& c = pack.grains[g].cg;
      mismatched += "\n  grain " + std::to_string(g) + " at (" + std::to_string(c[0]) + ", " + std::to_string(c[1]) +
                    ", " + std::to_string(c[2]) + ") mm: its tetrahedra fill " +
                    std::to_string(result.region_volume_mm3[g]) + " mm3 of its " + std::to_string(expected) + " mm3 (" +
                    format_relative(result.region_volume_mm3[g] / expected - 1.0) + ")";
    }
  }
  if (n_mismatched > 0)
    throw std::runtime_error("mesh: " + std::to_string(n_mismatched) +
                             " grain(s) overlap others after the clean-up, so TetGen's regions do not "
                             "match the grains (try another --merge-radius):" + mismatched);
  const double pore_expected = (hi.x - lo.x) * (hi.y - lo.y) * (hi.z - lo.z) - grains_volume;
  if (std::abs(result.pore_volume_mm3 - pore_expected) > std::max(1e-6 * pore_expected, steiner_allowance))
    throw std::runtime_error("mesh: the pore space's tetrahedra fill " + std::to_string(result.pore_volume_mm3) +
                             " mm3 of its " + std::to_string(pore_expected) + " mm3: grains overlap");

  std::string face_text;
  if (window) {
    // Cut to the window; regions take the grains' ids in the whole pack.
    stage("cutting the mesh to the window");
    // Points near a plane are snapped onto it first (window_clip.h), as far as a quarter of the
    // merge radius (the clean-up moves nodes that far anyway); where that flattens a tetrahedron,
    // less.
    const TetSoup whole{mesh.points, mesh.tets, region};
    TetSoup soup;
    const auto& w = window->box;
    result.window_volume_mm3 = (w[1] - w[0]) * (w[3] - w[2]) * (w[5] - w[4]);
    std::string why;
    std::vector<double> volumes;  // of the accepted cut's tetrahedra
    for (const double snap : {0.25 * radius, 0.05 * radius, 0.01 * radius, 0.0}) {
      soup = clip_to_window(whole, window->box, snap);
      why.clear();
      volumes.clear();
      double total = 0.0;
      for (std::size_t t = 0; t < soup.region.size() && why.empty(); ++t) {
        const int* v = soup.tets.data() + 4 * t;
        double* p = soup.points.data();
        volumes.push_back(tet_volume(p + 3 * v[0], p + 3 * v[1], p + 3 * v[2], p + 3 * v[3]));
        if (!(volumes.back() > 0.0)) why = "a tetrahedron without volume";
        total += volumes.back();
      }
      if (why.empty() && std::abs(total - result.window_volume_mm3) > 1e-9 * result.window_volume_mm3)
        why = "tetrahedra that fill " + std::to_string(total) + " mm3 of its " +
              std::to_string(result.window_volume_mm3) + " mm3";
      if (why.empty()) {
        result.window_snap_mm = snap;
        break;
      }
    }
    if (!why.empty()) throw std::runtime_error("mesh: the window cut left " + why);
    for (int& r : soup.region)
      if (r > 0) r = static_cast<int>(window->original_id[static_cast<std::size_t>(r - 1)]) + 1;
    mesh.points = soup.points;
    mesh.tets = soup.tets;
    region = soup.region;
    result.nodes = mesh.points.size() / 3;
    result.tetrahedra = region.size();
    result.region_volume_mm3.assign(window->pack_grains, 0.0);
    result.pore_volume_mm3 = 0.0;
    result.min_tet_volume_mm3 = std::numeric_limits<double>::infinity();
    for (std::size_t t = 0; t < result.tetrahedra; ++t) {
      const double vol = volumes[t];
      if (region[t] == 0) result.pore_volume_mm3 += vol;
      else result.region_volume_mm3[static_cast<std::size_t>(region[t] - 1)] += vol;
      result.min_tet_volume_mm3 = std::min(result.min_tet_volume_mm3, vol);
    }
    result.window_grains = n_grains;
    face_text = window_faces(soup, result.window_cut_faces, result.window_cut_area_mm2);
  }

  const TetShapes shapes = measure_tet_shapes(mesh.points, mesh.tets);
  result.quality = shapes.summary;
  result.switches = switches;
  result.failed_attempts = output.earlier_failures;
  result.boundary_steiner = switches.find('Y') == std::string::npos;
  result.steiner_points = mesh.points.size() / 3 > n_nodes + 8 ? mesh.points.size() / 3 - (n_nodes + 8) : 0;
  if (!output.poly_only.empty()) {
    write_file_atomically(output.poly_only, poly);
    return result;
  }

  // pack.node, pack.ele: TetGen's formats, numbered from 1; each tetrahedron's attribute is its
  // region (0 pore, grain id + 1).
  std::string node_text = "# settle3d pack mesh: nodes (units mm, y up)\n";
  append_number(node_text, static_cast<unsigned long long>(result.nodes));
  node_text += " 3 0 0\n";
  for (std::size_t i = 0; i < result.nodes; ++i) {
    append_number(node_text, static_cast<unsigned long long>(i + 1));
    for (std::size_t k = 0; k < 3; ++k) {
      node_text += ' ';
      append_number(node_text, mesh.points[3 * i + k]);
    }
    node_text += '\n';
  }
  std::string ele_text = "# settle3d pack mesh: tetrahedra, attribute = region (0 pore, grain id + 1)\n";
  append_number(ele_text, static_cast<unsigned long long>(result.tetrahedra));
  ele_text += " 4 1\n";
  for (std::size_t t = 0; t < result.tetrahedra; ++t) {
    append_number(ele_text, static_cast<unsigned long long>(t + 1));
    for (std::size_t k = 0; k < 4; ++k) {
      ele_text += ' ';
      append_number(ele_text, static_cast<unsigned long long>(mesh.tets[4 * t + k] + 1));
    }
    ele_text += ' ';
    append_number(ele_text, static_cast<unsigned long long>(region[t]));
    ele_text += '\n';
  }

  // pack.vtu: VTK XML unstructured grid (ASCII), cell data region and grain (-1: pore), and each
  // tetrahedron's quality, so that ParaView can threshold the slivers.
  std::string vtu = "<?xml version=\"1.0\"?>\n"
                    "<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
                    "<UnstructuredGrid>\n<Piece NumberOfPoints=\"";
  append_number(vtu, static_cast<unsigned long long>(result.nodes));
  vtu += "\" NumberOfCells=\"";
  append_number(vtu, static_cast<unsigned long long>(result.tetrahedra));
  vtu += "\">\n<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < 3 * result.nodes; ++i) {
    append_number(vtu, mesh.points[i]);
    vtu += (i % 3 == 2) ? '\n' : ' ';
  }
  vtu += "</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (std::size_t t = 0; t < result.tetrahedra; ++t)
    for (std::size_t k = 0; k < 4; ++k) {
      append_number(vtu, static_cast<unsigned long long>(mesh.tets[4 * t + k]));
      vtu += k == 3 ? '\n' : ' ';
    }
  vtu += "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (std::size_t t = 0; t < result.tetrahedra; ++t) {
    append_number(vtu, static_cast<unsigned long long>(4 * (t + 1)));
    vtu += '\n';
  }
  vtu += "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
  for (std::size_t t = 0; t < result.tetrahedra; ++t) vtu += "10\n";  // VTK_TETRA
  vtu += "</DataArray>\n</Cells>\n<CellData Scalars=\"region\">\n"
         "<DataArray type=\"Int32\" Name=\"region\" format=\"ascii\">\n";
  for (std::size_t t = 0; t < result.tetrahedra; ++t) {
    append_number(vtu, static_cast<unsigned long long>(region[t]));
    vtu += '\n';
  }
  vtu += "</DataArray>\n<DataArray type=\"Int32\" Name=\"grain\" format=\"ascii\">\n";
  for (std::size_t t = 0; t < result.tetrahedra; ++t) {
    if (region[t] == 0) {
      vtu += "-1";
    } else {
      append_number(vtu, static_cast<unsigned long long>(region[t] - 1));
    }
    vtu += '\n';
  }
  for (const auto& [name, values] : {std::pair{"radius_ratio", &shapes.radius_ratio},
                                     std::pair{"min_dihedral_deg", &shapes.min_dihedral_deg}}) {
    vtu += std::string("</DataArray>\n<DataArray type=\"Float64\" Name=\"") + name + "\" format=\"ascii\">\n";
    for (double v : *values) {
      // A tetrahedron too flat for its volume to show in doubles has an infinite ratio; VTK
      // reads no "inf", so it is written as the largest double.
      append_number(vtu, std::isfinite(v) ? v : std::numeric_limits<double>::max());
      vtu += '\n';
    }
  }
  vtu += "</DataArray>\n</CellData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";

  const std::filesystem::path& dir = output.dir;
  std::filesystem::create_directories(dir);
  write_file_atomically(dir / "pack.poly", poly);
  write_file_atomically(dir / "pack.node", node_text);
  write_file_atomically(dir / "pack.ele", ele_text);
  write_file_atomically(dir / "pack.vtu", vtu);
  if (window) write_file_atomically(dir / "pack.face", face_text);
  write_file_atomically(dir / "mesh.json", mesh_json(result));
  return result;
}

// The grains whose bounds reach into the window, as a pack of their own.
Pack window_subpack(const Pack& pack, const std::array<double, 6>& w, WindowCut& cut) {
  Pack sub;
  sub.scene = pack.scene;
  sub.shapes = pack.shapes;
  sub.stats = pack.stats;
  cut.box = w;
  cut.pack_grains = pack.grains.size();
  for (std::size_t g = 0; g < pack.grains.size(); ++g) {
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
    for (std::uint32_t i = 0; i < pack.vertex_count(g); ++i) {
      const auto v = pack.vertex(g, i);
      for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], v[a]), hi[a] = std::max(hi[a], v[a]);
    }
    bool inside = true;
    for (int a = 0; a < 3; ++a) inside = inside && hi[a] > w[2 * a] && lo[a] < w[2 * a + 1];
    if (!inside) continue;
    cut.original_id.push_back(static_cast<std::uint32_t>(g));
    sub.grains.push_back(pack.grains[g]);
    const double* v = pack.vertex_data(g);
    sub.vertices.insert(sub.vertices.end(), v, v + 3 * std::size_t{pack.vertex_count(g)});
  }
  sub.index_vertices();
  return sub;
}

MeshResult mesh_or_plc(const Pack& whole, const MeshOptions& options, const MeshOutput& output) {
  if (whole.grains.empty()) throw InputError("mesh: the pack has no grains");
  WindowCut cut;
  Pack windowed;
  if (options.window) {
    const auto& w = *options.window;
    for (int a = 0; a < 3; ++a) {
      const double lo = whole.scene.box_origin[a], hi = lo + whole.scene.box_size[a];
      if (!(w[2 * a] < w[2 * a + 1]) || w[2 * a] < lo || w[2 * a + 1] > hi)
        throw InputError(std::string("mesh: --window: the ") + "xyz"[a] + " range " + format_mm(w[2 * a]) + ".." +
                         format_mm(w[2 * a + 1]) + " mm is not an increasing range inside the box (" + format_mm(lo) +
                         ".." + format_mm(hi) + " mm)");
    }
    if (!output.poly_only.empty()) throw InputError("mesh: a window is for `mesh`, not for `export --format poly`");
    windowed = window_subpack(whole, w, cut);
    if (windowed.grains.empty()) throw InputError("mesh: --window: no grain reaches into the window");
  }
  const Pack& pack = options.window ? windowed : whole;
  const WindowCut* window = options.window ? &cut : nullptr;
  const double sieve = pack.smallest_sieve();
  const double radius = options.merge_radius_mm;
  if (!std::isfinite(radius))
    throw InputError("mesh: merge radius must be a finite number of mm (<= 0: default), got " +
                     std::to_string(radius));
  if (radius > kMaxRadiusFraction * sieve)
    throw InputError("mesh: merge radius " + std::to_string(radius) + " mm is more than 10 % of the "
                     "smallest grain's sieve diameter (" + std::to_string(sieve) + " mm)");
  const std::string switches = tetgen_switches(options.tetgen_switches);
  const std::string fallback = tetgen_switches(options.tetgen_switches, false);
  // Default radius: the clean-up occasionally leaves a contact TetGen cannot recover or an overlap
  // (docs/analysis.md); another radius moves the nodes differently and usually avoids it. So the
  // default tries a few radii around 2 % and reports the one that worked. A radius given is the
  // only one tried.
  std::vector<double> radii;
  if (radius > 0.0) {
    radii.push_back(radius);
  } else {
    for (const double factor : kDefaultRadiusFactors) radii.push_back(factor * kDefaultRadiusFraction * sieve);
  }
  MeshOutput this_output = output;
  // Each attempt's stages are said with its number among those that may come (the radii with
  // exact surfaces, then the radii with Steiner points on them).
  const std::size_t attempts = (options.surfaces != MeshOptions::Surfaces::steiner ? radii.size() : 0) +
                               (options.surfaces != MeshOptions::Surfaces::exact ? radii.size() : 0);
  std::size_t attempt_number = 0;
  bool timed_out = false;
  auto attempt = [&](double r, const std::string& with) -> std::optional<MeshResult> {
    ++attempt_number;
    MeshOptions numbered = options;
    if (options.progress) {
      const std::string prefix = "attempt " + std::to_string(attempt_number) + " of at most " + std::to_string(attempts) +
                                 " (merge radius " + format_mm(r) + " mm, -" + with + "): ";
      numbered.progress = [&options, prefix](const std::string& what) { options.progress(prefix + what); };
    }
    try {
      return mesh_with_radius(pack, r, with, this_output, numbered, window);
    } catch (const std::runtime_error& e) {
      timed_out = timed_out || dynamic_cast<const TetgenTimeout*>(&e) != nullptr;
      this_output.earlier_failures.push_back("radius " + format_mm(r) + " mm, -" + with + ": " + e.what());
      if (options.progress) options.progress("merge radius " + format_mm(r) + " mm, -" + with + " failed (" + e.what() + ")");
      return std::nullopt;
    }
  };
  using Surfaces = MeshOptions::Surfaces;
  // Fail fast: once TetGen's quality refinement has run out of time, the other radii would
  // only spend the time limit again on the same features.
  if (options.surfaces != Surfaces::steiner)
    for (std::size_t k = 0; k < radii.size(); ++k) {
      if (std::optional<MeshResult> m = attempt(radii[k], switches)) return *m;
      if (timed_out && k + 1 < radii.size()) {
        attempt_number += radii.size() - k - 1;
        if (options.progress)
          options.progress("TetGen's quality refinement ran out of time: the other merge radii are skipped");
        break;
      }
    }
  // Exact surfaces failed (or were not asked for): TetGen may put Steiner points on them (said
  // in the result and mesh.json). Without quality refinement that is quick, so every radius is
  // tried: another radius cleans the contacts up differently.
  if (options.surfaces != Surfaces::exact) {
    if (options.progress && options.surfaces == Surfaces::automatic)
      options.progress("retrying without -Y: TetGen may add Steiner points on the surfaces");
    for (const double r : radii)
      if (std::optional<MeshResult> m = attempt(r, fallback)) return *m;
  }
  std::string failures;
  for (const std::string& f : this_output.earlier_failures) failures += "\n  " + f;
  throw std::runtime_error(std::string("mesh: no ") + (radius > 0.0 ? "" : "default ") +
                           "merge radius gave a valid mesh, with or without -Y:" + failures +
                           "\nWhat may help: mesh a part of the pack with --window x0,x1,y0,y1,z0,z1; "
                           "--surfaces steiner (no quality refinement, the quickest); another --merge-radius; "
                           "a longer --tetgen-time-limit when TetGen ran out of time");
}

}  // namespace

MeshResult mesh_pack(const Pack& pack, const MeshOptions& options, const std::filesystem::path& dir) {
  return mesh_or_plc(pack, options, {dir, {}, {}});
}

MeshResult write_tetgen_plc(const Pack& pack, const MeshOptions& options, const std::filesystem::path& poly_file) {
  if (poly_file.empty()) throw InputError("mesh: no .poly file name given");
  return mesh_or_plc(pack, options, {{}, poly_file, {}});
}

}  // namespace s3d

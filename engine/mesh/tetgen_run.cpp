#include "tetgen_run.h"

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
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <string_view>

#include "settle3d/errors.h"
#include "tetgen_log.h"
#include "text_format.h"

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

// Characters the appended switches may contain: TetGen's quality, volume, optimisation,
// tolerance and verbosity switches and their numbers. Those that would change what we read back
// (-r, -d, -c, -N, -E, -I, -o2, -w, -v, -m, -i, -s, -k, -g ...) are refused, and so is -X
// (inexact arithmetic), which can only make a run less robust.
constexpr char kAllowedSwitchChars[] = "0123456789.+-/epqaAYQVOSTMCDfnBFJ";

// The PLC in TetGen's input structure (numbered from 0; one polygon per facet; no volume bounds).
void fill_tetgenio(const PolyComplex& plc, tetgenio& in) {
  in.firstnumber = 0;
  in.numberofpoints = static_cast<int>(plc.node_count());
  in.pointlist = new REAL[plc.points.size()];
  std::copy(plc.points.begin(), plc.points.end(), in.pointlist);
  in.numberoffacets = static_cast<int>(plc.facet_count());
  in.facetlist = new tetgenio::facet[plc.facet_count()];
  in.facetmarkerlist = new int[plc.facet_count()];
  for (std::size_t i = 0; i < plc.facet_count(); ++i) {
    tetgenio::facet& f = in.facetlist[i];
    f.numberofpolygons = 1;
    f.polygonlist = new tetgenio::polygon[1];
    f.numberofholes = 0;
    f.holelist = nullptr;
    const std::uint64_t first = plc.facet_start[i], count = plc.facet_start[i + 1] - first;
    f.polygonlist[0].numberofvertices = static_cast<int>(count);
    f.polygonlist[0].vertexlist = new int[count];
    for (std::uint64_t k = 0; k < count; ++k) f.polygonlist[0].vertexlist[k] = static_cast<int>(plc.facet_nodes[first + k]);
    in.facetmarkerlist[i] = plc.facet_marker[i];
  }
  in.numberofregions = static_cast<int>(plc.region_count());
  in.regionlist = new REAL[5 * plc.region_count()];
  for (std::size_t r = 0; r < plc.region_count(); ++r) {
    for (int k = 0; k < 4; ++k) in.regionlist[5 * r + k] = plc.regions[4 * r + k];
    in.regionlist[5 * r + 4] = -1.0;  // no volume bound
  }
}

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
  const auto forget = [](auto*&... pointers) { ((pointers = nullptr), ...); };
  forget(m.bgm, m.points, m.tetrahedrons, m.subfaces, m.tet2segpool, m.flippool, m.cavetetlist, m.caveshlist,
         m.subsegstack, m.idx2facetlist, m.segmentendpointslist, m.highordertable);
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

std::string said(std::FILE* log) {
  const std::string s = tetgen_said(log);
  return s.empty() ? s : " (TetGen: " + s + ")";
}

}  // namespace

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
TetMesh tetrahedralize_isolated(const std::string& switches, const PolyComplex& plc, double time_limit_s) {
  tetgenio in;
  fill_tetgenio(plc, in);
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

std::string tetgen_switches(const std::string& extra, bool exact_boundary) {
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
    throw InputError("mesh: TetGen switches \"" + extra + "\": a radius-edge ratio bound of " + three_digits(b.minratio) +
                     " cannot be met (a regular tetrahedron has 0.61, and no mesh of a pack is all regular "
                     "tetrahedra); give 1 or more, e.g. q1.2");
  return all;
}

// Volume of tetrahedron a, b, c, d, (b - a) x (c - a) . (d - a) / 6, positive for TetGen's
// output order (and VTK's). Evaluated with TetGen's exact orientation predicate (set up by the
// run), whose sign is right even for the flattest sliver (where the plain formula in doubles can
// round to zero or below: flat faces of mica give some). Shewchuk's orient3d is the determinant
// of a - d, b - d, c - d, which is -6 times this volume.
void set_up_exact_volumes(Vec3 extent) { exactinit(0, 0, 0, extent.x, extent.y, extent.z); }

double exact_tet_volume(const double* a, const double* b, const double* c, const double* d) {
  // TetGen's predicate takes non-const pointers but only reads.
  return -orient3d(const_cast<REAL*>(a), const_cast<REAL*>(b), const_cast<REAL*>(c), const_cast<REAL*>(d)) / 6.0;
}


}  // namespace s3d

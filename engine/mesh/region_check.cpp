#include "region_check.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include "text_format.h"

namespace s3d {
namespace {

std::string format_relative(double r) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%+.2e", r);
  return buf;
}

}  // namespace

RegionMesh read_regions(TetMesh&& mesh, const MeshPlc& plc, MeshResult& result) {
  // The exact predicate is set up for the box here (TetGen ran in another process).
  set_up_exact_volumes(plc.hi - plc.lo);
  const std::size_t n_grains = plc.grains;
  RegionMesh out;
  out.soup.points = std::move(mesh.points);
  out.soup.tets = std::move(mesh.tets);
  const std::size_t n = mesh.region.size();
  out.soup.region.resize(n);
  out.volume.resize(n);
  result.nodes = out.soup.points.size() / 3;
  result.tetrahedra = n;
  result.region_volume_mm3.assign(n_grains, 0.0);
  result.pore_volume_mm3 = 0.0;
  result.min_tet_volume_mm3 = std::numeric_limits<double>::infinity();
  const double* p = out.soup.points.data();
  for (std::size_t t = 0; t < n; ++t) {
    const int* v = out.soup.tets.data() + 4 * t;
    const double vol = exact_tet_volume(p + 3 * v[0], p + 3 * v[1], p + 3 * v[2], p + 3 * v[3]);
    if (!(vol > 0.0)) throw std::runtime_error("mesh: TetGen returned a tetrahedron without volume");
    const auto attr = static_cast<long long>(std::llround(mesh.region[t]));
    const int region = (attr >= 1 && attr <= static_cast<long long>(n_grains)) ? static_cast<int>(attr) : 0;
    out.soup.region[t] = region;
    out.volume[t] = vol;
    if (region == 0) {
      result.pore_volume_mm3 += vol;
    } else {
      result.region_volume_mm3[static_cast<std::size_t>(region - 1)] += vol;
    }
    result.min_tet_volume_mm3 = std::min(result.min_tet_volume_mm3, vol);
  }
  return out;
}

void check_regions(const Pack& pack, const CleanSurfaces& clean, const MeshPlc& plc, bool steiner_on_surfaces,
                   MeshResult& result) {
  const double diagonal = kern::norm(plc.hi - plc.lo);
  double grains_volume = 0.0, steiner_allowance = 0.0;
  std::string mismatched;
  std::size_t n_mismatched = 0;
  for (std::size_t g = 0; g < plc.grains; ++g) {
    const double expected = clean.grain_volume[g];
    grains_volume += expected;
    const double layer = steiner_on_surfaces ? 10.0 * kTetgenTolerance * diagonal * pack.grains[g].area : 0.0;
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
  const Vec3 e = plc.hi - plc.lo;
  const double pore_expected = e.x * e.y * e.z - grains_volume;
  if (std::abs(result.pore_volume_mm3 - pore_expected) > std::max(1e-6 * pore_expected, steiner_allowance))
    throw std::runtime_error("mesh: the pore space's tetrahedra fill " + std::to_string(result.pore_volume_mm3) +
                             " mm3 of its " + std::to_string(pore_expected) + " mm3: grains overlap");
}

}  // namespace s3d

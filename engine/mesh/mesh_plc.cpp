#include "mesh_plc.h"

#include <algorithm>
#include <cstdint>

#include "text_format.h"

namespace s3d {

MeshPlc make_mesh_plc(const Pack& pack, const CleanSurfaces& clean, const std::array<double, 6>* window) {
  Aabb nodes;
  for (const Vec3& p : clean.nodes) nodes.grow(p);
  double largest = 0.0;
  for (const PackGrain& g : pack.grains) largest = std::max(largest, g.sieve_diameter);
  const double margin = 0.25 * largest;
  const Aabb around = nodes.expanded(margin);
  Vec3 lo = around.lo, hi = around.hi;
  if (window) {  // the meshed box must hold the whole window, also where no grain reaches
    const auto& w = *window;
    lo = {std::min(lo.x, w[0] - margin), std::min(lo.y, w[2] - margin), std::min(lo.z, w[4] - margin)};
    hi = {std::max(hi.x, w[1] + margin), std::max(hi.y, w[3] + margin), std::max(hi.z, w[5] + margin)};
  }

  MeshPlc plc;
  plc.lo = lo;
  plc.hi = hi;
  plc.surface_nodes = clean.nodes.size();
  plc.surface_faces = clean.faces.size();
  plc.grains = pack.grains.size();
  PolyComplex& c = plc.complex;
  c.points.reserve(3 * (clean.nodes.size() + 8));
  for (const Vec3& p : clean.nodes) c.points.insert(c.points.end(), {p.x, p.y, p.z});
  for (int k = 0; k < 8; ++k)
    c.points.insert(c.points.end(), {(k & 1) ? hi.x : lo.x, (k & 2) ? hi.y : lo.y, (k & 4) ? hi.z : lo.z});
  // Facet markers: the grain inside + 1 (so TetGen merges coplanar neighbours of one grain only),
  // the box -1.
  for (const SurfaceFace& f : clean.faces) c.add_facet(f.v, f.inner + 1);
  const std::uint64_t b = clean.nodes.size();
  const int box[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : box) c.add_facet(std::array<std::uint64_t, 4>{b + q[0], b + q[1], b + q[2], b + q[3]}, -1);

  // Regions: a point inside each grain (attribute grain id + 1) and one in the margin (pore, 0).
  for (std::size_t g = 0; g < pack.grains.size(); ++g) {
    const auto& cg = pack.grains[g].cg;
    const Vec3 p = interior_point(clean, static_cast<std::int32_t>(g), Vec3{cg[0], cg[1], cg[2]});
    c.regions.insert(c.regions.end(), {p.x, p.y, p.z, static_cast<double>(g + 1)});
  }
  c.regions.insert(c.regions.end(), {lo.x + 0.5 * margin, lo.y + 0.5 * margin, lo.z + 0.5 * margin, 0.0});
  return plc;
}

std::string mesh_plc_text(const MeshPlc& plc, double merge_radius, const std::string& switches) {
  const PolyComments comments{
      "# settle3d pack as a TetGen PLC, contacts cleaned up (merge radius " + three_digits(merge_radius) +
          " mm), the box around it as 6 facets (marker -1); grain facets marked grain id + 1; units mm, y up.\n"
          "# Mesh it as settle3d did: tetgen -" + switches + " pack.poly (region attribute: 0 pore, grain id + 1)\n",
      "# Part 1 - nodes: <count> <dimension> <attributes> <boundary markers>\n",
      "# Part 2 - facets: <count> <boundary markers>; each: <polygons> <holes> <marker>, then the polygon\n",
      "# Part 3 - holes\n", "# Part 4 - regions: <id> <x> <y> <z> <attribute> <max volume>\n"};
  return tetgen_poly_text(plc.complex, comments);
}

}  // namespace s3d

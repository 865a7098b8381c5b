// The piecewise linear complex TetGen meshes (paper section 13): the cleaned grain surfaces
// (contact_cleanup.h), a box around them, a region point inside each grain and one in the pore.
// The second value of the mesh pipeline (docs/architecture.md, "The mesh pipeline").
#pragma once

#include <array>
#include <string>

#include "contact_cleanup.h"
#include "geometry.h"
#include "tetgen_poly.h"

namespace s3d {

struct MeshPlc {
  PolyComplex complex;  // the surfaces' nodes, then the box's 8 corners; facets likewise
  Vec3 lo, hi;          // the meshed box
  std::size_t surface_nodes = 0;
  std::size_t surface_faces = 0;
  std::size_t grains = 0;  // region points 0 .. grains - 1 are the grains' (attribute id + 1), the last the pore's
};

// The box is the pack's bounds plus a quarter of the largest sieve diameter, so that the pore
// space around the outer grains is meshed too and no grain touches it; with a window it holds
// the whole window too.
MeshPlc make_mesh_plc(const Pack& pack, const CleanSurfaces& clean, const std::array<double, 6>* window);

// As TetGen's .poly, with a header that says how it was made and how to mesh it again.
std::string mesh_plc_text(const MeshPlc& plc, double merge_radius, const std::string& switches);

}  // namespace s3d

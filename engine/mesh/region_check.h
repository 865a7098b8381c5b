// TetGen's tetrahedra read back and checked against the PLC they came from: each region's
// tetrahedra must fill exactly its grain's cleaned surface, and the pore the rest of the box.
// TetGen does not always notice facets that cross (grains overlapping by more than the clean-up
// can mend): it may mesh them anyway, giving a region what belongs to its neighbour. Such a mesh
// fails here and nothing is written. The third value of the mesh pipeline.
#pragma once

#include "contact_cleanup.h"
#include "mesh_plc.h"
#include "settle3d/mesh.h"
#include "tetgen_run.h"
#include "window_clip.h"

namespace s3d {

// The mesh with integer regions (0 pore, grain id + 1) and each tetrahedron's exact volume.
struct RegionMesh {
  TetSoup soup;
  std::vector<double> volume;  // per tetrahedron, mm3
};

// Region attributes above the grains' are pore pockets that no region point reached (enclosed by
// grains): pore too. Fills result's nodes, tetrahedra, region and pore volumes and smallest
// tetrahedron; throws std::runtime_error for a tetrahedron without volume.
RegionMesh read_regions(TetMesh&& mesh, const MeshPlc& plc, MeshResult& result);

// Throws std::runtime_error (naming up to four grains) when a region's volume is not its cleaned
// grain's, or the pore's is not the box minus the grains. With Steiner points on the surfaces
// (no -Y), TetGen places them to within its tolerance, which allows a layer that thick (ten
// times, for their spread) over each grain's area beside the rounding bound. Sets
// result.max_region_volume_error_rel.
void check_regions(const Pack& pack, const CleanSurfaces& clean, const MeshPlc& plc, bool steiner_on_surfaces,
                   MeshResult& result);

}  // namespace s3d

// `mesh --window`: the grains that reach into the window as a pack of their own, and the checked
// mesh of that sub-pack cut exactly to the window (window_clip.h), its regions renumbered to the
// grains' ids in the whole pack. The fourth step of the mesh pipeline.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "region_check.h"
#include "settle3d/pack.h"

namespace s3d {

// Meshing a window: the sub-pack of the grains that reach into it, their ids in the whole pack.
struct WindowCut {
  std::array<double, 6> box;
  std::vector<std::uint32_t> original_id;
  std::size_t pack_grains = 0;
};

// The grains whose bounds reach into the window w (x0, x1, y0, y1, z0, z1), as a pack of their own.
Pack window_subpack(const Pack& pack, const std::array<double, 6>& w, WindowCut& cut);

// Cuts the mesh to the window. Points near a plane are snapped onto it first (window_clip.h), as
// far as a quarter of the merge radius (the clean-up moves nodes that far anyway); where that
// flattens a tetrahedron, less. Throws std::runtime_error when no snap gives tetrahedra with
// volume that fill the window. Refreshes result's counts and volumes for the cut mesh.
RegionMesh cut_to_window(const RegionMesh& whole, const WindowCut& window, double merge_radius, MeshResult& result);

}  // namespace s3d

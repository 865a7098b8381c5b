// The clean-up before tetrahedralisation (paper section 13): the grains of a pack touch in
// points, a vertex of one on a face or an edge of another, and TetGen needs a piecewise linear
// complex whose facets meet only in shared vertices and edges. The clean-up merges nodes of
// different grains that are closer than a merge radius, puts every node that lies within the
// radius of another grain's surface into that surface (splitting its face or edge there), splits
// edges that pass within the radius of each other at a common node, and where two grains lie on
// each other over an area (flat faces of mica and feldspar, an edge lying on a face) makes that
// area one set of faces both grains share. The result is one surface complex: every face once,
// labelled with the grain inside it and the grain (or pore) outside it.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "geometry.h"
#include "settle3d/pack.h"

namespace s3d {

inline constexpr std::int32_t kPoreRegion = -1;

// A triangle of the cleaned surfaces, counter-clockwise seen from the `outer` side: its normal
// points out of grain `inner` into `outer` (another grain at a contact face, or kPoreRegion).
struct SurfaceFace {
  std::array<std::uint32_t, 3> v{};
  std::int32_t inner = kPoreRegion;
  std::int32_t outer = kPoreRegion;
};

struct CleanSurfaces {
  std::vector<Vec3> nodes;  // only nodes some face uses
  std::vector<SurfaceFace> faces;
  std::vector<double> grain_volume;  // mm3, enclosed by each grain's cleaned surface
  std::size_t moved_nodes = 0;       // input nodes moved or merged into another
  std::size_t contact_nodes = 0;     // nodes on two or more grains
  std::size_t contact_faces = 0;     // faces two grains share
  // Pairs of touching grains that could not be joined (intricate flat contacts): separated by
  // a narrow gap instead, the smaller grain giving way; and pairs where even that failed (they
  // still touch: TetGen will refuse the complex).
  std::size_t separated_contacts = 0;
  std::size_t unresolved_contacts = 0;
  double max_volume_change = 0.0;    // largest |cleaned - original| / original grain volume
};

// merge_radius in mm, > 0. Serial and fully ordered: the result depends on the pack only.
CleanSurfaces clean_contacts(const Pack& pack, double merge_radius);

// Faces of `grain` as seen from outside it (each face's nodes in that order), for volumes and
// inside tests.
std::vector<std::array<std::uint32_t, 3>> grain_surface(const CleanSurfaces& s, std::int32_t grain);

// Generalised winding number of a closed surface about p: 1 inside, 0 outside.
double winding_number(const std::vector<Vec3>& nodes,
                      const std::vector<std::array<std::uint32_t, 3>>& surface, Vec3 p);

// A point inside the grain's cleaned surface, well away from it, for TetGen's region list: the
// hint (the grain's centre of gravity, inside any convex grain) when it is, else the surface's
// centroid, else points just inside its faces. Throws std::runtime_error when none is inside.
Vec3 interior_point(const CleanSurfaces& s, std::int32_t grain, Vec3 hint);

}  // namespace s3d

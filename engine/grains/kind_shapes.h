// The shape templates of one grain kind, whatever its shapes come from (the scene's grain.shape):
// the paper's morphed icosphere (one template on the icosphere's topology), a parametric family
// (ellipsoid, superellipsoid: one template; sand_grain: `variants` of them), or the shapes of a
// file (one template each). Every template is centred on its centroid with its principal extents
// along x, y, z, so make_prototype scales it to a sieve diameter as it does the built-in types.
//
// Files go through one path (docs/grains.md, "Shapes from files"): read, check (closed, oriented,
// 2-manifold, no self-intersection, positive volume), convex hull, optional decimation. The
// pathway's contact finding, pivoting and support polygon assume convex grains, so a grain is
// its shape's hull; the volume that adds is reported.
#pragma once

#include <cstdint>
#include <vector>

#include "morphology.h"
#include "settle3d/scene.h"
#include "topology.h"

namespace s3d {

struct KindShape {
  ShapeTemplate shape;  // shape.topology is left for the library to set
  Topology topology;
  double hull_volume_added = 0.0;   // (hull - file shape) / file shape volume; 0 for built-in shapes
  double decimation_volume_lost = 0.0;  // (hull - decimated) / hull volume
};

// Throws InputError "<scene>: <kind key>.shape: <what>" for a shape file that is missing or
// fails a check (the file's own message, naming the shape), or a family parameter out of range.
std::vector<KindShape> make_kind_shapes(const Scene& scene, std::uint32_t kind);

// What the shapes of a kind came to, for the scene and the report.
ShapeSummary summarize(const std::vector<KindShape>& shapes);

}  // namespace s3d

// Grain morphology (paper section 4): the unit icosphere is stretched to the grain's axis ratios,
// clamped to borders (nodes beyond a border are reset to it: cubic feldspar, flat mica), roughened
// by seeded radial noise, and finally scaled so that its sieve diameter is the one drawn from its
// size fraction.
//
// Sieve diameter (docs/grains.md): a grain passes a square mesh when its intermediate axis fits,
// so the sieve diameter is taken as the intermediate of the three principal extents (the grain's
// extents along its own x, y, z before it is posed). For a sphere it is the diameter.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "icosphere.h"
#include "topology.h"
#include "rng.h"
#include "settle3d/scene.h"  // Morphology

namespace s3d {

// Presets of the three mineral types. Axis ratios chosen from common sandstone grain shapes
// (documented in docs/grains.md with the reasons); scene files may override each field.
Morphology morphology_preset(const std::string& type);
bool is_known_grain_type(const std::string& type);

// A grain's mesh in its own frame: centre of gravity at the origin, principal extents along x,
// y, z. Shares the topology of its refinement level (or of its shape file).
struct GrainPrototype {
  std::uint32_t topology = 0;      // index into GrainLibrary::topologies
  std::vector<Vec3> vertices;
  MeshProperties properties;       // centroid is (0, 0, 0) up to rounding
  double sieve_diameter = 0.0;     // mm
  double bounding_radius = 0.0;    // largest |vertex|, mm: every point of the grain is within it
};

// Shape of a morphology at unit scale before roughness: built once per grain type.
struct ShapeTemplate {
  std::uint32_t topology = 0;  // index into GrainLibrary::topologies (set by the library)
  std::vector<Vec3> vertices;  // stretched and clamped unit icosphere
  double intermediate_extent = 0.0;
  double max_diameter = 0.0;   // of the unroughened template, reused when roughness is 0
  // Largest roughness that cannot turn a face inward: noise moves each node radially by at most
  // roughness x its radius; a face tilts by about (2 x that) / (its smallest altitude), so a
  // quarter of min(altitude / radius) keeps every face within 30 degrees of where it was.
  double max_roughness = 0.0;
};

ShapeTemplate make_shape_template(const Icosphere& sphere, const Morphology& morphology);

// Fills the template's extents, diameter and roughness bound from its vertices (centred on the
// origin, principal extents along x, y, z) and its triangles.
void finish_shape_template(ShapeTemplate& shape, const std::vector<Triangle>& triangles);

// Scales the template to the sieve diameter and applies roughness drawn from rng (no draws when
// roughness is 0).
GrainPrototype make_prototype(const ShapeTemplate& shape, const Topology& topology,
                              const Morphology& morphology, double sieve_diameter, Rng& rng);

}  // namespace s3d

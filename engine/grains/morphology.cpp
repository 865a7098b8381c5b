#include "morphology.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace s3d {

Morphology morphology_preset(const std::string& type) {
  Morphology m;
  if (type == "quartz") {
    // Equant, near-spherical: mildly elongated like most detrital quartz (b/a ~ 0.9, c/a ~ 0.8).
    m.axis_ratios = {1.0, 0.9, 0.8};
  } else if (type == "feldspar") {
    // Cubical: an equant ellipsoid with every node beyond 75 % of a semi-axis reset to that
    // border, which cuts six flat faces (cleavage planes) into it.
    m.axis_ratios = {1.0, 0.9, 0.8};
    m.clamp = {0.75, 0.75, 0.75};
  } else if (type == "mica") {
    // Flat cuboid: stretched to a 1 : 0.8 : 0.2 plate and clamped at 80 % so that its faces and
    // rim are flat.
    m.axis_ratios = {1.0, 0.8, 0.2};
    m.clamp = {0.8, 0.8, 0.8};
  } else {
    throw std::invalid_argument("unknown grain type: " + type);
  }
  return m;
}

bool is_known_grain_type(const std::string& type) {
  return type == "quartz" || type == "feldspar" || type == "mica";
}

ShapeTemplate make_shape_template(const Icosphere& sphere, const Morphology& morphology) {
  ShapeTemplate shape;
  shape.vertices.reserve(sphere.vertices.size());
  const auto& r = morphology.axis_ratios;
  const auto& c = morphology.clamp;
  for (const Vec3& v : sphere.vertices) {
    Vec3 p{v.x * r[0], v.y * r[1], v.z * r[2]};
    p.x = std::clamp(p.x, -c[0] * r[0], c[0] * r[0]);
    p.y = std::clamp(p.y, -c[1] * r[1], c[1] * r[1]);
    p.z = std::clamp(p.z, -c[2] * r[2], c[2] * r[2]);
    shape.vertices.push_back(p);
  }
  finish_shape_template(shape, sphere.topology.triangles);
  return shape;
}

void finish_shape_template(ShapeTemplate& shape, const std::vector<Triangle>& triangles) {
  Aabb box;
  for (const Vec3& p : shape.vertices) box.grow(p);
  std::array<double, 3> extent{box.hi.x - box.lo.x, box.hi.y - box.lo.y, box.hi.z - box.lo.z};
  std::sort(extent.begin(), extent.end());
  shape.intermediate_extent = extent[1];
  shape.max_diameter = max_vertex_distance(shape.vertices);

  double ratio = std::numeric_limits<double>::infinity();
  for (const Triangle& t : triangles) {
    const Vec3 a = shape.vertices[t.v[0]], b = shape.vertices[t.v[1]], d = shape.vertices[t.v[2]];
    const double twice_area = kern::norm(kern::cross(b - a, d - a));
    const double longest = std::max({kern::norm(b - a), kern::norm(d - b), kern::norm(a - d)});
    const double radius = std::max({kern::norm(a), kern::norm(b), kern::norm(d)});
    if (longest > 0.0 && radius > 0.0) ratio = std::min(ratio, twice_area / longest / radius);
  }
  shape.max_roughness = 0.25 * ratio;
}

GrainPrototype make_prototype(const ShapeTemplate& shape, const Topology& topology,
                              const Morphology& morphology, double sieve_diameter, Rng& rng) {
  GrainPrototype proto;
  proto.topology = shape.topology;
  const double scale = sieve_diameter / shape.intermediate_extent;
  proto.vertices.resize(shape.vertices.size());
  for (std::size_t i = 0; i < shape.vertices.size(); ++i) {
    double f = scale;
    if (morphology.roughness > 0.0) f *= 1.0 + morphology.roughness * (2.0 * rng.uniform01() - 1.0);
    proto.vertices[i] = f * shape.vertices[i];
  }
  proto.properties = compute_properties(proto.vertices, topology);
  proto.properties.max_diameter = morphology.roughness > 0.0 ? max_vertex_distance(proto.vertices)
                                                             : scale * shape.max_diameter;
  // Move the solid centre of gravity to the origin; the principal extents stay along x, y, z.
  const Vec3 cg = proto.properties.centroid;
  for (Vec3& v : proto.vertices) v -= cg;
  proto.properties.centroid = {};
  proto.sieve_diameter = sieve_diameter;
  double r2 = 0.0;
  for (const Vec3& v : proto.vertices) r2 = std::max(r2, kern::norm2(v));
  proto.bounding_radius = std::sqrt(r2);
  return proto;
}

}  // namespace s3d

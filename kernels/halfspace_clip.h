// Clipping one triangle to a half-space {x : dot(n, x) <= d} (Sutherland-Hodgman for one plane).
//
// Used to measure grains that stick out of the box exactly: clip every triangle of a closed mesh,
// close the cut with a fan over the cut edges, repeat per box face, then integrate volume and area
// (engine/src/box_clip.h). The result is a polygon of up to 4 corners (in the triangle's winding)
// and, when the plane crosses the triangle, the cut edge from where the boundary leaves the
// half-space to where it re-enters. The cap that closes the solid runs along the cut edges the
// other way (entry -> exit), which makes its normal point out of the half-space.
//
// Corners exactly on the plane count as inside; an edge touching the plane at one end then yields
// a zero-length piece, which adds nothing to any integral.
#pragma once

#include "kernels/vec3.h"

namespace s3d::kern {

struct ClippedTriangle {
  Vec3 corner[4];
  int count = 0;        // 0 (all outside), 3 or 4
  bool cut = false;     // the plane crosses the triangle
  Vec3 exit{}, entry{}; // cut edge, in the polygon's winding: exit -> entry
};

inline ClippedTriangle clip_triangle_halfspace(Vec3 a, Vec3 b, Vec3 c, Vec3 n, double d) {
  const Vec3 v[3] = {a, b, c};
  const double dist[3] = {dot(n, a) - d, dot(n, b) - d, dot(n, c) - d};
  ClippedTriangle out;
  bool has_exit = false, has_entry = false;
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    const bool in_i = dist[i] <= 0.0, in_j = dist[j] <= 0.0;
    if (in_i) out.corner[out.count++] = v[i];
    if (in_i != in_j) {
      // Interpolate from the inside corner so the same edge shared by two triangles yields the
      // same point bit for bit (the mesh stays closed after clipping).
      const int inside = in_i ? i : j, outside = in_i ? j : i;
      const double t = dist[inside] / (dist[inside] - dist[outside]);
      const Vec3 p = v[inside] + t * (v[outside] - v[inside]);
      out.corner[out.count++] = p;
      if (in_i) {
        out.exit = p;
        has_exit = true;
      } else {
        out.entry = p;
        has_entry = true;
      }
    }
  }
  out.cut = has_exit && has_entry;
  if (out.count < 3) out.count = 0;
  return out;
}

}  // namespace s3d::kern

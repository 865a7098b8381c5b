// Shape quality of one tetrahedron, as mesh users judge it: the radius ratio and the dihedral
// angles. A flat "sliver" (four nearly coplanar nodes spread around a square) has a good
// radius-edge ratio, which TetGen's -q bounds, yet a radius ratio in the thousands and dihedral
// angles near 0 and 180 degrees, which ruin the conditioning of a finite-element stiffness matrix.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "kernels/vec3.h"

namespace s3d::kern {

struct TetQuality {
  // Circumradius over three times the inradius, R / (3 r): 1 for the regular tetrahedron, growing
  // without bound as the tetrahedron flattens (Verdict's and ParaView's "Radius Ratio").
  // Infinite for a tetrahedron without volume.
  double radius_ratio = std::numeric_limits<double>::infinity();
  double min_dihedral_deg = 0.0, max_dihedral_deg = 180.0;  // over its six edges
};

inline TetQuality tet_quality(Vec3 a, Vec3 b, Vec3 c, Vec3 d) {
  const Vec3 u = b - a, v = c - a, w = d - a;
  const double six_volume = dot(u, cross(v, w));
  TetQuality q;
  if (!(std::abs(six_volume) > 0.0)) return q;
  const double volume = std::abs(six_volume) / 6.0;

  // Face normals (|n| = twice the face's area), all pointing out of the tetrahedron: the face
  // opposite a vertex points away from it.
  const double s = six_volume > 0.0 ? 1.0 : -1.0;
  const Vec3 n[4] = {
      cross(c - b, d - b) * s,  // opposite a
      cross(w, v) * s,          // opposite b: (a, d, c)
      cross(u, w) * s,          // opposite c: (a, b, d)
      cross(v, u) * s,          // opposite d: (a, c, b)
  };
  double area = 0.0;
  for (const Vec3& f : n) area += 0.5 * norm(f);
  const double inradius = 3.0 * volume / area;

  // Circumcentre relative to a: (|u|^2 v x w + |v|^2 w x u + |w|^2 u x v) / (2 u . (v x w)).
  const Vec3 o = (cross(v, w) * dot(u, u) + cross(w, u) * dot(v, v) + cross(u, v) * dot(w, w)) * (0.5 / six_volume);
  q.radius_ratio = norm(o) / (3.0 * inradius);

  // The dihedral angle at the edge shared by faces i and j is pi minus the angle between their
  // outward normals; atan2 keeps it accurate near 0 and 180 degrees, where acos of the cosine
  // would lose half the digits.
  constexpr double kDegrees = 180.0 / 3.14159265358979323846;
  q.min_dihedral_deg = 180.0;
  q.max_dihedral_deg = 0.0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      const double between = std::atan2(norm(cross(n[i], n[j])), dot(n[i], n[j]));
      const double dihedral = 180.0 - between * kDegrees;
      q.min_dihedral_deg = std::min(q.min_dihedral_deg, dihedral);
      q.max_dihedral_deg = std::max(q.max_dihedral_deg, dihedral);
    }
  return q;
}

}  // namespace s3d::kern

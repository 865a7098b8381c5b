// Stability of a grain on its contacts (paper sections 5 and 11, Fig. 9).
//
// The support polygon is the convex hull of the contacts' vertical projections (x, z). The grain
// is stable when its CG's projection lies inside it (on its boundary counts, within tolerance).
// Otherwise it tips about the part of the polygon nearest to the CG's projection:
//  - an edge (two contacts): hinge about the axis through them; the contacts on the far side of
//    that edge lose contact (they rise as the CG goes down);
//  - a corner (one contact): pivot about it alone. A hinge would need the other end to pull,
//    since the CG's projection lies beyond that end along the edge.
// For three contacts this agrees with Fig. 9 wherever the CG's projection lies beyond one edge
// and between the perpendiculars at its ends: the contact opposite that edge is lost. Fig. 9
// splits the corner regions between the two adjacent edges by bisecting lines and keeps a hinge;
// there the far contact of either hinge would have to pull, so this rule pivots about the corner
// instead (docs/pathway.md). Whether the CG lies above or below the contact plane does not change
// which contacts rise: only the horizontal projections decide that. Any number of contacts works
// the same way, so a face landing flat on a face is a polygon, not an error.
#pragma once

#include <vector>

#include "geometry.h"

namespace s3d {

struct SupportDecision {
  enum class Kind { stable, pivot, hinge };
  Kind kind = Kind::pivot;
  int a = -1, b = -1;          // indices into the points (b only for a hinge)
  std::vector<int> hull;       // hull corners (indices), counter-clockwise in (x, z)
};

// points: contact positions (only x and z are used); tol: length tolerance in mm.
SupportDecision decide_support(const std::vector<Vec3>& points, Vec3 cg, double tol);

// Slope of the plane through three contacts against the horizontal, in radians (the sliding
// test, section 11).
double contact_plane_slope(Vec3 a, Vec3 b, Vec3 c);

}  // namespace s3d

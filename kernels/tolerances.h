// Every tolerance the kernels use, named once, with its unit and what it protects.
//
// The kernels are exact closed forms evaluated in double precision; the tolerances below only
// decide the degenerate cases (parallel, vertical, tangent) and make the inside tests inclusive so
// that a contact exactly on a shared edge or vertex is found by at least one of the neighbouring
// features instead of slipping between them. Dimensionless values are relative to the feature
// sizes involved, so they hold for 2 um silt and 2 mm gravel alike.
#pragma once

namespace s3d::kern {

// Slack on barycentric / segment parameters (dimensionless). A point whose parameters lie within
// this of the boundary counts as inside: s >= -kParamSlack, s <= 1 + kParamSlack. Protects contacts
// on shared edges and vertices (s + t = 1, s = 0) from being missed by rounding on both sides.
// The contact it admits lies at most kParamSlack x edge length outside the feature.
inline constexpr double kParamSlack = 1e-12;

// Sine of the angle below which two directions count as parallel (dimensionless). Used for
// horizontally parallel edges (zero determinant of A.17/A.18) and for triangles seen edge-on from
// above (vertical faces: zero denominator of A.5/A.6). Cramer's rule divides by this determinant,
// so below it the closed form loses more than 1e-16 / kParallelSine = 1e-6 relative accuracy.
inline constexpr double kParallelSine = 1e-10;

// Contact tolerance relative to the moving grain's sieve diameter (dimensionless). Features within
// this distance of the moving grain count as touching it. Rounding in a pose is ~1e-16 relative;
// 1e-9 leaves six orders of margin and is three below the pack tests' interpenetration limit.
inline constexpr double kContactRelTol = 1e-9;

// Contacts closer together than this, relative to the moving grain's sieve diameter, are one
// touching spot (a vertex on a face is found as the vertex-face pair and again through the
// vertex's edges). Far above kContactRelTol, far below any feature size (1e-3 at refinement 5).
inline constexpr double kContactMergeRel = 1e-6;

// Facing test of preselection and post-selection for vertical motion (dimensionless, the y
// component of a unit normal). Only settled faces with n_y > kFacingNormalY and falling faces with
// n_y < -kFacingNormalY can meet head-on; faces within it are vertical and only graze. Skipping a
// face that tilts by less than this from vertical can let a vertex sink into it by at most
// kFacingNormalY x the face's height (1e-9 relative), far below the pack tests' 1e-6.
inline constexpr double kFacingNormalY = 1e-9;

// A support whose normal turns with the grain (a settled vertex on a face of the grain) stops
// bearing when that normal turns past horizontal. The turn is carried on until the normal's y
// component reaches -kReleaseNormalY (dimensionless), so that the fall that follows sees the face
// clearly turned away (not within kFacingNormalY of vertical, where it could count either way).
inline constexpr double kReleaseNormalY = 1e-6;

// Before a turn, every touching feature pair is probed at kSeparationProbe (radians): its signed
// distance may not fall below -kSeparationSlackRel x the grain size (rounding of distances taken
// relative to the axis is ~1e-16 of the size). At this probe a pair that curves into its contact
// at second order (a tangent start) is seen going in, while one that separates at first order
// faster than 1e-4 rad x its curvature is seen going out (pathway.cpp).
inline constexpr double kSeparationProbe = 1e-4;
inline constexpr double kSeparationSlackRel = 1e-13;

// Rotation kernels (rotation_contact.h).
// A meeting angle computed this far below zero (rad) is a contact that exists now, up to
// rounding, not one almost a full turn ahead: it is taken as 0. Near the axis the meeting angle of
// a contact that exists now is only known to ~1e-11 rad (rounding of 1e-16 x size over a radius
// 1e-3 of the size, amplified by the quadratic), hence 1e-9; a contact found up to 1e-9 rad "late"
// in the past only stops a turn that would push into it.
inline constexpr double kAngleSlack = 1e-9;
// Shadow rule (section 10): a moving feature only hits a surface it moves into, v . n below
// -kApproachSine |v| |n|. At an exact graze the crossing angles come from acos of a value one
// rounding below 1, which puts them ~1.5e-8 rad apart and makes the graze look like an entry
// with an approach sine of ~1.5e-8; 1e-7 classes those as grazes. A true entry that shallow
// dips into the surface by at most rho x (1e-7)^2 / 2 ~ 5e-15 x rho before leaving it again.
inline constexpr double kApproachSine = 1e-7;

}  // namespace s3d::kern

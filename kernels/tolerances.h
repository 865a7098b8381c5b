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
// The edge-edge kernel accepts a meeting of the moving and the fixed point when their distances
// from the axis and their axial coordinates agree within this many kParallelSine lengths (of the
// configuration's scale): the roots of the radius quadratic are polished, but a meeting that
// exists is never refused for the last digits.
inline constexpr double kMeetingSlackFactor = 1e3;

// Closest points of two segments (proximity.h): below this, relative to |d1|^2 |d2|^2, the
// segments count as parallel (the determinant of the normal equations cancels).
inline constexpr double kSegmentParallelRel = 1e-14;

// Rotation sweep (rotation_sweep.cpp), all relative to the moving grain's sieve diameter or
// dimensionless. Features this close to the axis have no reliable angle about it: their arc
// counts as full (never prunes).
inline constexpr double kNearAxisRel = 1e-6;
// A CG this close to the axis (horizontally in the frame) has no direction for the frame's x.
inline constexpr double kFrameRadialRel = 1e-12;
// Angular arcs are compared with this much slack (rad): they only prune, the kernels decide.
inline constexpr double kArcSlack = 1e-6;
// Slack of the sweep's angle bound, relative to the distances from the pivot involved: the
// edge-edge kernel accepts a meeting up to kMeetingSlackFactor x kParallelSine = 1e-7 of them
// apart; 1e-6 covers it tenfold.
inline constexpr double kBoundSlackRel = 1e-6;

// Pathway (pathway.cpp). Lengths relative to the grain's sieve diameter; directions as the size
// of a unit vector's component.
// A horizontal offset of the CG from a contact, or a hinge between two contacts, shorter than
// this is none: apex on apex, or one touching spot.
inline constexpr double kBalanceRel = 1e-9;
// A unit normal's horizontal part below this is none: a level surface, no slope to tip along.
inline constexpr double kLevelRel = 1e-9;
// A motion must lower the CG at more than this of its rate's scale to count as going down.
inline constexpr double kDescentRel = 1e-9;
// The torque about a hinge (the CG's descent rate there) below this, relative to the lever, is
// none: the CG lies in the vertical plane through the axis.
inline constexpr double kTorqueRel = 1e-12;
// A constrained pivot's axis is turned this far (as a sine) to the separating side of each
// contact, so that none is left grazing.
inline constexpr double kPivotMargin = 1e-3;
// Creep: over every kCreepWindow moves the CG must come down by kCreepRel of the grain size, or
// the grain is stuck (turning by tiny angles between the contacts of a face it leans on).
inline constexpr unsigned kCreepWindow = 64;
inline constexpr double kCreepRel = 1e-2;

// Batched rotation filters (rotation_batch.h). The trig-free estimates differ from the scalar
// kernels' values by ~1e-13 relative where they are used (docs/kernels.md); the margins are six
// orders above.
inline constexpr double kBatchBaryMargin = 1e-6;       // barycentric / segment parameters
inline constexpr double kBatchAngleMargin = 1e-6;      // sine and cosine of the turning angle
inline constexpr double kBatchEdgeAngleMargin = 1e-5;  // the same for edge-edge meetings
inline constexpr double kBatchMissBand = 1e-6;         // a miss must be this clear (relative)
inline constexpr double kBatchTangentBand = 1e-6;      // 1 - |cos alpha| below this: near-tangent, kept
inline constexpr double kBatchRootConditioning = 1e-10;  // discriminant below this x its terms: kept
inline constexpr double kBatchSliverRel = 1e-10;       // triangle height^2 below this x rho^2: kept
inline constexpr double kBatchParallelBand = 2e-20;    // |N_xy|^2 / |N|^2 below this: kept (scalar: 1e-20)
inline constexpr double kBatchFlatBand = 4e-20;        // (dz / length)^2 below this: kept (scalar: 1e-20)
inline constexpr double kBatchLinearBand = 1e-10;      // |A| / size^2 below this: kept (scalar: 1e-12)
inline constexpr double kBatchAxialGapRel = 1e-12;     // (axial gap / size)^2 above this: apart (1e-6)
inline constexpr double kBatchNearAxisRel2 = 1e-2;     // (radius / edge length)^2 below this: kept

}  // namespace s3d::kern

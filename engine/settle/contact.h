// A contact: a point where the moving grain touches a settled grain, the floor or a side wall,
// with the normal of the touched surface there (pointing from it towards the moving grain).
#pragma once

#include <cstdint>
#include <vector>

#include "geometry.h"

namespace s3d {

enum class ContactKind : std::uint8_t { grain, floor, wall };

struct Contact {
  Vec3 point{};
  Vec3 normal{};  // unit; from the obstacle towards the moving grain
  ContactKind kind = ContactKind::grain;
  std::uint32_t other = 0;    // settled grain id, or wall index (Boundary::wall_normal)
  bool normal_moves = false;  // the normal is the moving grain's face (a settled vertex on it):
                              // it turns with the grain
};

using ContactSet = std::vector<Contact>;
static_assert(sizeof(Contact) == 64);  // point, normal (48); kind, other, normal_moves padded to 16

// One pair of touching features as found, before pairs at the same spot are merged into a
// contact: what the pathway needs to tell whether a motion pulls the pair apart or pushes it
// into each other (a merged contact has one normal; the pairs under it may each need another).
struct TouchingPair {
  enum class Kind : std::uint8_t {
    vertex_plane,  // moving vertex m0 on the settled plane through s0 with normal n
    plane_vertex,  // settled vertex s0 on the plane of moving triangle m0
    edge_edge,     // moving edge m0-m1 on settled edge s0-s1; n points out of the settled solid
  };
  Kind kind = Kind::vertex_plane;
  std::uint32_t m0 = 0, m1 = 0;
  Vec3 s0{}, s1{}, n{};
};

using TouchingPairs = std::vector<TouchingPair>;
static_assert(sizeof(TouchingPair) == 88);  // kind and two ids (12, padded to 16), three Vec3 (72)

}  // namespace s3d

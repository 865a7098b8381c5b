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

}  // namespace s3d

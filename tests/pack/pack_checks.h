// Shared pack checks for the pack tests: they judge a pack from its geometry alone, with the
// independent checker in tests/reference/pack_checker.h (exact predicates), not the engine's
// contact bookkeeping.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "settle3d/pack.h"
#include "tests/reference/pack_checker.h"

namespace s3d::test {

using namespace s3d::ref;

// Interpenetration limit, relative to grain size (issue: 1e-6 of the smaller grain's size).
inline constexpr double kDepthRel = 1e-6;
// "Touching" for the resting checks, relative to the grain's diameter.
inline constexpr double kTouchRel = 1e-8;

inline void expect_no_interpenetration(const Pack& pack) {
  const PackCheck c = check_interpenetration(pack, kDepthRel);
  EXPECT_TRUE(c.ok()) << c.message();
}

// Translation-only packs: every grain touches the floor, a side wall or another grain.
inline void expect_every_grain_touches_something(const Pack& pack) {
  const ContactCheck c = check_resting(pack, kTouchRel);
  EXPECT_TRUE(c.ok()) << c.message();
}

// Rotation packs: every grain not resting on the floor (or, with sides = "stop", on a wall)
// rests on >= 3 contacts whose support polygon contains its CG's vertical projection.
inline void expect_every_grain_stable(const Pack& pack) {
  const ContactCheck c = check_resting(pack, kTouchRel);
  ASSERT_EQ(c.grains.size(), pack.grains.size());
  std::size_t bad = 0;
  std::string first;
  for (std::size_t g = 0; g < c.grains.size(); ++g) {
    const ref::GrainContacts& gc = c.grains[g];
    if (gc.on_floor) continue;
    bool on_wall = false;
    for (bool w : gc.on_wall) on_wall |= w;
    if (on_wall && pack.scene.sides == SidesMode::stop) continue;
    const bool stable = gc.contacts.size() >= 3 &&
                        cg_inside_support(gc.contact_positions(), gc.centroid, 1e-9 * gc.diameter);
    if (!stable) {
      if (bad++ < 5)
        first += " grain " + std::to_string(g) + " (" + std::to_string(gc.contacts.size()) + " contacts)";
    }
  }
  EXPECT_EQ(bad, 0u) << "grains not resting on a support polygon:" << first;
}

}  // namespace s3d::test

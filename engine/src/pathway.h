// The pathway of one grain (paper section 11): from creation to rest. Translation-only scenes
// ("t" models) drop the grain once and it settles at its first contact, as in the paper.
#pragma once

#include <cstdint>

#include "falling_grain.h"
#include "settle3d/scene.h"
#include "vertical_drop.h"

namespace s3d {

enum class Outcome {
  settled,          // joins the settled store
  removed_sliding,  // stable, but its contact plane is steeper than the friction angle
  removed_jammed,   // could neither rest nor move on
};

struct PathwayResult {
  Outcome outcome = Outcome::settled;
  std::uint32_t steps = 0;  // translations + rotations
  bool forced_stop = false;  // hit the step cap (kept where it stopped)
};

class Pathway {
 public:
  Pathway(const Scene& scene, VerticalDrop& drop);

  PathwayResult run(FallingGrain& grain);

 private:
  const Scene& scene_;
  VerticalDrop& drop_;
};

}  // namespace s3d

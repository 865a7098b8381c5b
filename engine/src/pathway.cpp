#include "pathway.h"

namespace s3d {

Pathway::Pathway(const Scene& scene, VerticalDrop& drop) : scene_(scene), drop_(drop) {}

PathwayResult Pathway::run(FallingGrain& grain) {
  PathwayResult result;
  const DropResult hit = drop_.drop(grain);
  grain.set_cg({grain.cg().x, hit.cg_y, grain.cg().z});
  result.steps = 1;
  return result;
}

}  // namespace s3d

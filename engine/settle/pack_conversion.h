// The one place where a settled grain's record crosses between the engine and the Pack (the value
// analysis, exports and pack.s3d see): SettledGrain <-> PackGrain, a whole store -> Pack, and a
// saved Pack -> store and grid (resuming an interrupted run).
#pragma once

#include "falling_grain.h"
#include "finite_volume_grid.h"
#include "grain_stream.h"
#include "settle3d/pack.h"
#include "settled_store.h"

namespace s3d {

// The record of a grain that has just settled at the grain's pose; `steps`: its pathway moves.
SettledGrain settled_record(const GrainSpec& spec, const FallingGrain& grain, std::span<const Vec3> world,
                            std::uint32_t steps);

PackGrain pack_grain(const SettledGrain& grain);
// `bounds` is not kept in a Pack: it comes from the vertices.
SettledGrain settled_grain(const PackGrain& grain, const Aabb& bounds);

Pack make_pack(const Scene& scene, const SettledStore& store, RunStats stats);

// Puts a saved pack's grains back into an empty store and grid, in id order. Throws InputError
// naming pack_name when a grain's topology is none of the store's.
void resume_from(const Pack& pack, SettledStore& store, FiniteVolumeGrid& grid, const std::string& pack_name);

}  // namespace s3d

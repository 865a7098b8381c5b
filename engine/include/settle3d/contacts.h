// Who touches whom in a finished pack: grain-grain contacts (coordination numbers), and grains
// on the floor or a side wall. Found from the geometry: two grains touch when their surfaces come
// closer than tol_rel x the smaller grain's sieve diameter.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "settle3d/pack.h"

namespace s3d {

struct GrainContacts {
  std::uint32_t grains = 0;  // other grains touched (periodic images count as the grain)
  bool floor = false;
  bool wall = false;
};

struct PackContacts {
  double tol_rel = 0.0;
  std::vector<GrainContacts> per_grain;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;  // a < b, ascending
  // Histogram of grain-grain contacts per grain: histogram[k] = grains with k contacts.
  std::vector<std::size_t> histogram;
  double mean = 0.0;  // mean grain-grain contacts per grain
};

PackContacts find_contacts(const Pack& pack, double tol_rel = 1e-8);

// Mean grain-grain contacts of the grains whose CG lies in the region [lo, hi].
double mean_contacts_in(const Pack& pack, const PackContacts& contacts, const std::array<double, 3>& lo,
                        const std::array<double, 3>& hi);

}  // namespace s3d

// Analysis of a pack (paper section 12): porosities, inner surface, sorting and the settled mass
// spectrum, counting only what lies inside the box (grains that stick out are clipped exactly).
#pragma once

#include <string>
#include <vector>

#include "settle3d/pack.h"
#include "settle3d/axis.h"

namespace s3d {

struct ClassShare {
  std::string type;      // quartz, feldspar, mica
  std::string fraction;  // DIN 4022 name or custom_<min>-<max>
  double target_percent = 0.0;   // from the scene
  double settled_percent = 0.0;  // of the grain mass inside the box
};

struct SortingCoefficients {
  double p25_mm = 0.0, p75_mm = 0.0;  // sizes at 25 % and 75 % of the cumulative mass (finest first)
  double paper_p75_over_p25 = 0.0;    // the paper's eq. 9 as printed
  double trask_sqrt_q3_over_q1 = 0.0; // Trask (1932): So = sqrt(Q3 / Q1)
};

// One bed of a layered pack (Scene::layers): the slab from the layer below's top to its own, and
// the grains of its kinds.
struct LayerAnalysis {
  double bottom_mm = 0.0, top_mm = 0.0;  // above the floor: the slab the scene asks for
  // Where its settled grains actually lie, above the floor: the lowest and highest point of any of
  // them and the highest centre (fine grains sift below bottom_mm; a layer ends when the
  // deposit's surface reaches its top, so grains stand above it by up to about a grain).
  double grains_lowest_mm = 0.0, grains_highest_mm = 0.0, centres_highest_mm = 0.0;
  std::size_t grains_in_box = 0;         // its grains with any part inside the box
  double porosity = 0.0;                 // of the slab, every grain clipped to it exactly
  SortingCoefficients sorting;           // of its grains (mass inside the box)
  std::vector<ClassShare> mass_percent;  // its classes, settled percent of the layer's mass
};

struct PackAnalysis {
  std::size_t grains_in_box = 0;   // grains with any part inside the box
  std::size_t grains_settled = 0;  // all settled grains
  double bulk_volume_mm3 = 0.0;
  double grain_volume_mm3 = 0.0;   // inside the box
  double inner_surface_mm2 = 0.0;  // grain surface inside the box
  double film_thickness_mm = 0.0004;  // bound water film, 0.4 um (eq. 12)
  double bound_volume_mm3 = 0.0;
  double porosity_total = 0.0;      // eq. 10
  double porosity_effective = 0.0;  // eq. 11
  SortingCoefficients sorting;
  // Per class; a pack of several layers merges classes of the same type and fraction, and has
  // no target (each layer has its own: `layers`).
  std::vector<ClassShare> mass_percent;
  std::vector<LayerAnalysis> layers;  // one per scene layer (one for a scene without layers)
  std::vector<double> grain_volume_in_box;  // per grain, mm3
  std::vector<double> grain_area_in_box;    // per grain, mm2
};

PackAnalysis analyze(const Pack& pack);

// An axis-aligned region of the box (a window away from walls, floor and top, or a slab).
struct Region {
  std::array<double, 3> lo{}, hi{};
};

// Porosity of a region: grains clipped exactly to it (periodic images included).
struct RegionPorosity {
  double volume_mm3 = 0.0, grain_volume_mm3 = 0.0, porosity = 0.0;
};
RegionPorosity porosity_in(const Pack& pack, const Region& region);

// The box shrunk by `margin_mm` from floor and top and from the side walls (InputError if nothing
// is left). Periodic sides are no walls: the window keeps the full x and z extent there.
Region interior_window(const Pack& pack, double margin_mm);

// Porosity in `slabs` equal slabs along an axis (exact, like the total porosity).
struct PorosityProfile {
  Axis axis = Axis::y;
  double slab_mm = 0.0;
  std::vector<double> centre_mm, porosity;
  std::vector<double> layer_tops_mm;  // y profiles of layered packs: each layer's top but the last
};
PorosityProfile porosity_profile(const Pack& pack, Axis axis, std::size_t slabs);

// Sorting coefficients from (sieve diameter, mass) samples; exposed for tests.
SortingCoefficients sorting_coefficients(std::vector<std::pair<double, double>> size_mass);

}  // namespace s3d

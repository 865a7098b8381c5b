// Grain-size fractions after DIN 4022 (paper section 6), bounds in mm.
#include <array>
#include <string>
#include <vector>

#include "settle3d/scene.h"

namespace s3d {
namespace {

struct Din4022Fraction {
  const char* name;
  double min_mm, max_mm;
};

constexpr std::array<Din4022Fraction, 7> kFractions{{
    {"fine_silt", 0.002, 0.0063},
    {"medium_silt", 0.0063, 0.02},
    {"coarse_silt", 0.02, 0.063},
    {"fine_sand", 0.063, 0.2},
    {"medium_sand", 0.2, 0.63},
    {"coarse_sand", 0.63, 2.0},
    {"fine_gravel", 2.0, 6.3},
}};

}  // namespace

bool din4022_fraction(const std::string& name, double& min_mm, double& max_mm) {
  for (const auto& f : kFractions) {
    if (name == f.name) {
      min_mm = f.min_mm;
      max_mm = f.max_mm;
      return true;
    }
  }
  return false;
}

const std::vector<std::string>& din4022_fraction_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const auto& f : kFractions) out.emplace_back(f.name);
    return out;
  }();
  return names;
}

}  // namespace s3d

// Pictures and plots of an analysis: thin-section PNGs and porosity profiles (CSV and PNG).
#pragma once

#include <filesystem>

#include "settle3d/analysis.h"
#include "settle3d/pack.h"
#include "settle3d/sections.h"

namespace s3d {

// Porosity profile as CSV (position, porosity) and as a PNG plot.
void write_profile_csv(const PorosityProfile& profile, const std::filesystem::path& path);
void write_profile_png(const PorosityProfile& profile, const std::filesystem::path& path);

// PNG of a section: pore space white, grains coloured by type, a scale bar; width in pixels.
void write_section_png(const Pack& pack, const Section& section, const std::filesystem::path& path,
                       int width_px = 1000);

}  // namespace s3d

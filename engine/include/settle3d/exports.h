// Writing a pack out (paper section 13 and what flow, thermal and mechanical simulators read).
// Every writer goes through a temporary file and a rename: a file is either complete or absent.
#pragma once

#include <filesystem>
#include <string>

#include "settle3d/analysis.h"
#include "settle3d/pack.h"

namespace s3d {

// Wavefront OBJ: one "o grain_<id>" per grain with its "v" and "f" lines (faces counter-clockwise
// seen from outside, indices global and 1-based).
void write_obj(const Pack& pack, const std::filesystem::path& path);

// VRML 2.0: one Shape (IndexedFaceSet) per grain, DEF grain_<id>, coloured by grain type.
void write_vrml(const Pack& pack, const std::filesystem::path& path);

// TetGen .poly (piecewise linear complex): every node once, every triangle a facet whose boundary
// marker is grain id + 1, and a region point (the grain's CG) with attribute grain id + 1.
void write_poly(const Pack& pack, const std::filesystem::path& path);

// report.json: the analysis figures and what happened during the run (README "Report").
void write_report(const Pack& pack, const PackAnalysis& analysis, const std::filesystem::path& path);
std::string report_json(const Pack& pack, const PackAnalysis& analysis);

// Short human summary for the end of a run.
std::string summary(const Pack& pack, const PackAnalysis& analysis);

// Display colour of a grain type (r, g, b in 0..1), shared by VRML, VTK and pictures.
std::array<double, 3> type_colour(const std::string& type);

}  // namespace s3d

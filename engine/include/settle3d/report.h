// What a run and an analysis report: report.json, analysis.json, the warnings about a pack unlike
// its scene, and the summary printed at the end of a run.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "settle3d/analysis.h"
#include "settle3d/contacts.h"
#include "settle3d/grain_shape.h"
#include "settle3d/pack.h"
#include "settle3d/sections.h"

namespace s3d {

// report.json: the analysis figures and what happened during the run (docs/cli.md, "Report").
void write_report(const Pack& pack, const PackAnalysis& analysis, const std::filesystem::path& path);
std::string report_json(const Pack& pack, const PackAnalysis& analysis);

// analysis.json of `settle3d analyze`: the report's figures plus thin sections, the interior
// window and contacts per grain.
struct AnalysisExtras {
  std::vector<Section> sections;
  Region window;
  RegionPorosity window_porosity;
  double window_contacts_mean = 0.0;
  const PackContacts* contacts = nullptr;
  const PackShapes* shapes = nullptr;  // shape descriptors per kind and the fabric tensors
};
void write_analysis_json(const Pack& pack, const PackAnalysis& analysis, const AnalysisExtras& extras,
                         const std::filesystem::path& path);

// What makes a run's pack unlike what its scene asked for, in words for the user, with the
// likely cause: most settled grains lying entirely outside the box (towers), or most dropped
// grains removed jammed. Empty for an ordinary pack; report.json keeps them as "warnings".
std::vector<std::string> run_warnings(const Pack& pack, const PackAnalysis& analysis);

// Short human summary for the end of a run.
std::string summary(const Pack& pack, const PackAnalysis& analysis);

}  // namespace s3d

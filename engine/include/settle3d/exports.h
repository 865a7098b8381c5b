// Writing a pack out (paper section 13 and what flow, thermal and mechanical simulators read).
// Every writer goes through a temporary file and a rename: a file is either complete or absent.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "settle3d/analysis.h"
#include "settle3d/contacts.h"
#include "settle3d/grain_shape.h"
#include "settle3d/pack.h"
#include "settle3d/sections.h"

namespace s3d {

// Wavefront OBJ: one "o grain_<id>" per grain with its "v" and "f" lines (faces counter-clockwise
// seen from outside, indices global and 1-based).
void write_obj(const Pack& pack, const std::filesystem::path& path);

// VRML 2.0: one Shape (IndexedFaceSet) per grain, DEF grain_<id>, coloured by grain type.
void write_vrml(const Pack& pack, const std::filesystem::path& path);

// The two files above, the same bytes, from one pass (each point's numbers formatted once): what
// settle3d run writes beside the pack. When `cancel` is set before they are complete, neither is
// written (each stays as it was, no temporary is left) and Cancelled (settle3d/errors.h) is thrown.
void write_viewer_files(const Pack& pack, const std::filesystem::path& obj, const std::filesystem::path& vrml,
                        const std::atomic<bool>* cancel = nullptr);

// The raw TetGen .poly (piecewise linear complex): every node once, every triangle a facet whose
// boundary marker is grain id + 1, and a region point (the grain's CG) with attribute grain id + 1.
// Grains touch in points and overlap by rounding, so TetGen rejects it where they touch; the PLC
// TetGen takes is write_tetgen_plc's (settle3d/mesh.h): contacts cleaned up, box added.
void write_poly(const Pack& pack, const std::filesystem::path& path);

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

// Grain list: id, type, fraction, sieve size, volume, area, largest vertex-to-vertex diameter,
// CG, orientation quaternion, number of grain-grain contacts, floor and wall contact, stream
// index, and what the analysis counts: in_box (1 when any volume lies inside the box) with the
// volume and surface inside it (periodic images included). The in-box columns add up to the
// report's grain volume and inner surface. Then the shape descriptors (settle3d/grain_shape.h):
// sphericity, principal extents L, I, S, elongation I/L, flatness S/I, convexity (empty when the
// hull failed), long and short axis (unit vectors, y >= 0), long-axis plunge, short axis from
// the vertical.
void write_grain_csv(const Pack& pack, const PackContacts& contacts, const PackAnalysis& analysis,
                     const PackShapes& shapes, const std::filesystem::path& path);

// Porosity profile as CSV (position, porosity) and as a PNG plot.
void write_profile_csv(const PorosityProfile& profile, const std::filesystem::path& path);
void write_profile_png(const PorosityProfile& profile, const std::filesystem::path& path);

// Display colour of a grain type (r, g, b in 0..1), shared by VRML, VTK and pictures.
std::array<double, 3> type_colour(const std::string& type);

// Binary STL: every triangle of every grain; the 16-bit attribute of each triangle holds the
// grain id + 1 (modulo 65536), the 80-byte header says so. (ASCII STL with one `solid
// grain_<id>` per grain: write_stl_ascii.)
// PNG of a section: pore space white, grains coloured by type, a scale bar; width in pixels.
void write_section_png(const Pack& pack, const Section& section, const std::filesystem::path& path,
                       int width_px = 1000);

void write_stl(const Pack& pack, const std::filesystem::path& path);
void write_stl_ascii(const Pack& pack, const std::filesystem::path& path);

// VTK XML PolyData (.vtp) for ParaView: the grains' triangles with per-cell data grain_id,
// type_id (index into the scene's grain kinds), volume_mm3, sieve_diameter_mm (the drawn sieve
// size) and max_diameter_mm (largest vertex-to-vertex distance), of the grain the cell belongs to.
void write_vtp(const Pack& pack, const std::filesystem::path& path);

// Voxel image of the box: uint8 .raw (x fastest, then y, then z) with a MetaImage .mhd header
// (DimSize, ElementSpacing, Offset in header_unit, pnextract's `Unit` key = metres per header unit,
// and a comment line after ElementDataFile naming the unit and the pore and grain values). Each
// voxel is classified by its centre, inside or outside the grains, exactly (ray parity along x
// with crossings computed in double).
struct VoxelOptions {
  enum class HeaderUnit { mm, um, m };
  double voxel_mm = 0.01;
  int pore_value = 0;  // value of pore voxels (0: pnextract's convention, 1: PoreSpy's True)
  HeaderUnit header_unit = HeaderUnit::mm;  // unit of ElementSpacing and Offset in the .mhd
  enum class Labels { none, grain, type } labels = Labels::none;  // optional label image
  std::uint64_t max_voxels = 2'000'000'000ULL;  // refuse (InputError) beyond this
};
const char* header_unit_name(VoxelOptions::HeaderUnit unit);  // "mm", "um", "m"

// A MetaImage header as write_voxels writes it (ITK's key order, `Unit`, ElementDataFile last,
// then the comment line "# settle3d: ... ; <values_comment>"), for other images of the box.
std::string metaimage_header(const std::array<std::uint64_t, 3>& dims, double voxel_mm,
                             const std::array<double, 3>& first_centre_mm, VoxelOptions::HeaderUnit unit,
                             const char* element_type, const std::string& data_file,
                             const std::string& values_comment);

// What a consumer reads right (docs/analysis.md, "Voxel images for pore-network tools"):
//  pnextract: pore 0, grain 1, header in um (its own default unit; `Unit = 1e-06` is written too);
//  porespy:   pore 1 (PoreSpy takes True as pore), header in m (the SI voxel_size OpenPNM wants).
enum class VoxelConsumer { pnextract, porespy };
void apply_voxel_preset(VoxelOptions& options, VoxelConsumer consumer);

struct VoxelResult {
  std::array<std::uint64_t, 3> dims{};
  double porosity = 0.0;  // fraction of pore voxels
};
// Writes <base>.raw and <base>.mhd (and, with labels, <base>_labels.raw/.mhd: grain id + 1 as
// uint32, or type id + 1 as uint8, 0 for pore). Throws InputError for voxel_mm <= 0 or a grid
// larger than max_voxels.
VoxelResult write_voxels(const Pack& pack, const VoxelOptions& options, const std::filesystem::path& base);

// The same image in memory (the Python module's Pack.voxels): values[i + nx (j + ny k)] is the
// voxel at x index i, y index j, z index k, pore_value for pore; voxel centres at
// first_centre_mm + voxel_mm * (i, j, k). With options.labels == grain, also each voxel's grain
// id + 1 (0 for pore; where grains overlap, the one with the higher id); other labels are not
// made here.
struct VoxelImage {
  std::array<std::uint64_t, 3> dims{};
  double voxel_mm = 0.0;
  std::array<double, 3> first_centre_mm{};
  std::vector<std::uint8_t> values;
  std::vector<std::uint32_t> grain_labels;
  double porosity = 0.0;
};
VoxelImage voxelize(const Pack& pack, const VoxelOptions& options);

// A voxel size a pack's image can mean something at: no larger than the pack's smallest grain
// (its sieve diameter; a larger voxel could not show that grain at all) nor than the box's
// smallest side (`--voxel 5` typed for 5 um made a 1 x 1 x 1 image at porosity 0 or 100 %).
// Throws InputError naming `option` and the largest sensible size. The image covers the box
// with whole voxels from its origin, so it reaches less than one voxel past the box's far sides
// (docs/analysis.md, "Exports for simulators").
void check_voxel_for_pack(const Pack& pack, double voxel_mm, const std::string& option);

}  // namespace s3d

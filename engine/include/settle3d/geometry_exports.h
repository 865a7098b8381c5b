// The pack's grain surfaces written out for viewers, meshers and simulators (paper section 13):
// OBJ, VRML, STL, VTK PolyData, TetGen's raw .poly. Every writer goes through a temporary file
// and a rename: a file is either complete or absent.
#pragma once

#include <array>
#include <atomic>
#include <filesystem>
#include <string>

#include "settle3d/pack.h"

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

// Binary STL: every triangle of every grain; the 16-bit attribute of each triangle holds the
// grain id + 1 (modulo 65536), the 80-byte header says so. (ASCII STL with one `solid
// grain_<id>` per grain: write_stl_ascii.)
void write_stl(const Pack& pack, const std::filesystem::path& path);
void write_stl_ascii(const Pack& pack, const std::filesystem::path& path);

// VTK XML PolyData (.vtp) for ParaView: the grains' triangles with per-cell data grain_id,
// type_id (index into the scene's grain kinds), volume_mm3, sieve_diameter_mm (the drawn sieve
// size) and max_diameter_mm (largest vertex-to-vertex distance), of the grain the cell belongs to.
void write_vtp(const Pack& pack, const std::filesystem::path& path);

// Binary PLY: float32 points with their grain's id and type colour, triangles as index lists;
// ~1.8 KB per grain at refinement 1, for ParaView and other mesh viewers. InputError beyond 2^31
// points (PLY's 32-bit indices).
void write_ply(const Pack& pack, const std::filesystem::path& path);

// Display colour of a grain type (r, g, b in 0..1), shared by VRML, VTK and pictures.
std::array<double, 3> type_colour(const std::string& type);

}  // namespace s3d

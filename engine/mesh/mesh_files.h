// The files of a mesh (docs/cli.md, "mesh"): TetGen's .node, .ele and, for a window, .face
// (numbered from 1), the VTK unstructured grid (core/vtk_xml.h) with each tetrahedron's region,
// grain and quality, mesh.json, and the PLC TetGen meshed (.poly). The last step of the mesh
// pipeline: the writers only format what the steps before computed.
#pragma once

#include <filesystem>
#include <string>

#include "mesh_quality.h"
#include "settle3d/mesh.h"
#include "window_clip.h"

namespace s3d {

// The window's boundary faces (marker -1 window pore, -2 grain cut by the window) and the faces
// between regions (marker grain id + 1; of the lower id between two grains), as TetGen .face
// text; counts the cut faces and their area (grain side) into result.
std::string window_face_text(const TetSoup& mesh, MeshResult& result);

std::string mesh_json(const MeshResult& result);

// Writes dir/pack.poly, pack.node, pack.ele, pack.vtu, pack.face (when face_text is not empty)
// and mesh.json, each atomically.
void write_mesh_files(const std::filesystem::path& dir, const TetSoup& mesh, const TetShapes& shapes,
                      const MeshResult& result, const std::string& poly_text, const std::string& face_text);

}  // namespace s3d

// VTK XML PolyData (.vtp) for ParaView and anything else built on VTK.
//
// Encoding: the XML header describes the arrays and all numbers follow as raw little-endian
// binary in one <AppendedData encoding="raw"> block (each array a UInt64 byte count, then its
// values; offsets in the header count from the byte after the '_' marker), as vtkXMLWriter writes
// with EncodeAppendedData off; read by VTK 9.1 (checked with vtkXMLPolyDataReader). Binary
// because a pack of 10^5 grains is hundreds of millions of numbers, which ASCII would make several
// times larger and slower to load, and doubles stay exact. No compression, so no zlib is needed.
//
// Cells are the triangles, grain after grain; each carries the figures of the grain it belongs
// to, so ParaView can colour, threshold or pick grains by id, kind, volume or size. `type_id` is
// the index of the grain's kind in the scene's [[grains]] list; `sieve_diameter_mm` the sieve
// size the generator drew (what the size fractions bound), `max_diameter_mm` the largest
// vertex-to-vertex distance of the refined, morphed grain (an elongated grain's exceeds its sieve
// size). `colour` is the type's display colour (type_colour, as in the VRML export) for
// "Map Scalars" off.
#include <bit>
#include <string>

#include "atomic_file.h"
#include "settle3d/exports.h"
#include "text_format.h"

namespace s3d {
namespace {

void put_le(std::string& out, std::uint64_t bits, int bytes) {
  for (int k = 0; k < bytes; ++k) out += static_cast<char>((bits >> (8 * k)) & 0xFF);
}
void put(std::string& out, std::int32_t v) { put_le(out, static_cast<std::uint32_t>(v), 4); }
void put(std::string& out, std::int64_t v) { put_le(out, static_cast<std::uint64_t>(v), 8); }
void put(std::string& out, double v) { put_le(out, std::bit_cast<std::uint64_t>(v), 8); }

struct ArrayLayout {
  const char* name;
  const char* type;
  int components;
  int value_bytes;
  std::uint64_t values;  // tuples * components
  std::uint64_t bytes() const { return 8 + values * static_cast<std::uint64_t>(value_bytes); }
};

void append_array_tag(std::string& out, const ArrayLayout& a, std::uint64_t offset) {
  out += "        <DataArray type=\"";
  out += a.type;
  out += "\" Name=\"";
  out += a.name;
  out += "\" NumberOfComponents=\"";
  append_number(out, static_cast<unsigned long long>(a.components));
  out += "\" format=\"appended\" offset=\"";
  append_number(out, static_cast<unsigned long long>(offset));
  out += "\"/>\n";
}

}  // namespace

void write_vtp(const Pack& pack, const std::filesystem::path& path) {
  const std::uint64_t grains = pack.grains.size();
  const std::uint64_t points = pack.vertices.size() / 3;
  const std::uint64_t cells = pack.triangle_count();

  // Appended blocks in the order they are written below.
  const ArrayLayout cell_arrays[] = {{"grain_id", "Int32", 1, 4, cells},
                                     {"type_id", "Int32", 1, 4, cells},
                                     {"volume_mm3", "Float64", 1, 8, cells},
                                     {"sieve_diameter_mm", "Float64", 1, 8, cells},
                                     {"max_diameter_mm", "Float64", 1, 8, cells},
                                     {"colour", "UInt8", 3, 1, 3 * cells}};
  const ArrayLayout point_array{"Points", "Float64", 3, 8, 3 * points};
  const ArrayLayout poly_arrays[] = {{"connectivity", "Int64", 1, 8, 3 * cells},
                                     {"offsets", "Int64", 1, 8, cells}};

  std::string out =
      "<?xml version=\"1.0\"?>\n"
      "<!-- settle3d pack, units mm, y up; cells are triangles with their grain's data -->\n"
      "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
      "  <PolyData>\n    <Piece NumberOfPoints=\"";
  append_number(out, static_cast<unsigned long long>(points));
  out += "\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"";
  append_number(out, static_cast<unsigned long long>(cells));
  out += "\">\n      <CellData Scalars=\"grain_id\">\n";
  std::uint64_t offset = 0;
  for (const ArrayLayout& a : cell_arrays) {
    append_array_tag(out, a, offset);
    offset += a.bytes();
  }
  out += "      </CellData>\n      <Points>\n";
  append_array_tag(out, point_array, offset);
  offset += point_array.bytes();
  out += "      </Points>\n      <Polys>\n";
  for (const ArrayLayout& a : poly_arrays) {
    append_array_tag(out, a, offset);
    offset += a.bytes();
  }
  out += "      </Polys>\n    </Piece>\n  </PolyData>\n  <AppendedData encoding=\"raw\">\n   _";

  out.reserve(out.size() + offset + 40);
  const auto block = [&](const ArrayLayout& a) { put_le(out, a.values * a.value_bytes, 8); };
  block(cell_arrays[0]);
  for (std::uint64_t g = 0; g < grains; ++g)
    for (std::size_t t = 0; t < pack.triangles_of(g).size(); ++t) put(out, static_cast<std::int32_t>(g));
  block(cell_arrays[1]);
  for (const PackGrain& pg : pack.grains)
    for (std::size_t t = 0; t < pack.shapes[pg.shape].triangles.size(); ++t) put(out, static_cast<std::int32_t>(pg.kind));
  block(cell_arrays[2]);
  for (const PackGrain& pg : pack.grains)
    for (std::size_t t = 0; t < pack.shapes[pg.shape].triangles.size(); ++t) put(out, pg.volume);
  block(cell_arrays[3]);
  for (const PackGrain& pg : pack.grains)
    for (std::size_t t = 0; t < pack.shapes[pg.shape].triangles.size(); ++t) put(out, pg.sieve_diameter);
  block(cell_arrays[4]);
  for (const PackGrain& pg : pack.grains)
    for (std::size_t t = 0; t < pack.shapes[pg.shape].triangles.size(); ++t) put(out, pg.max_diameter);
  block(cell_arrays[5]);
  for (const PackGrain& pg : pack.grains) {
    const auto c = type_colour(pack.scene.grains[pg.kind].type);
    for (std::size_t t = 0; t < pack.shapes[pg.shape].triangles.size(); ++t)
      for (double x : c) out += static_cast<char>(static_cast<unsigned char>(x * 255.0 + 0.5));
  }
  block(point_array);
  for (double x : pack.vertices) put(out, x);
  block(poly_arrays[0]);
  for (std::uint64_t g = 0; g < grains; ++g) {
    const auto base = static_cast<std::int64_t>(pack.grains[g].first_vertex);
    for (const auto& t : pack.triangles_of(g))
      for (std::uint32_t v : t) put(out, base + v);
  }
  block(poly_arrays[1]);
  for (std::uint64_t c = 1; c <= cells; ++c) put(out, static_cast<std::int64_t>(3 * c));
  out += "\n  </AppendedData>\n</VTKFile>\n";
  write_file_atomically(path, out);
}

}  // namespace s3d

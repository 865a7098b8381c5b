// Tables for spreadsheets and scripts: the grain list and porosity profiles.
#include <algorithm>
#include "atomic_file.h"
#include "settle3d/grain_table.h"
#include "settle3d/pictures.h"
#include "text_format.h"

namespace s3d {

void write_grain_csv(const Pack& pack, const PackContacts& contacts, const PackAnalysis& analysis,
                     const PackShapes& shapes, const std::filesystem::path& path) {
  std::string out =
      "id,type,fraction,sieve_mm,volume_mm3,area_mm2,max_diameter_mm,cg_x,cg_y,cg_z,q_w,q_x,q_y,q_z,"
      "contacts,on_floor,on_wall,stream_index,in_box,volume_in_box_mm3,area_in_box_mm2,"
      "sphericity,extent_l_mm,extent_i_mm,extent_s_mm,elongation,flatness,convexity,"
      "long_x,long_y,long_z,short_x,short_y,short_z,long_plunge_deg,short_from_vertical_deg,layer\n";
  for (std::size_t g = 0; g < pack.grains.size(); ++g) {
    const PackGrain& p = pack.grains[g];
    const GrainKind& kind = pack.scene.grains[p.kind];
    append_number(out, static_cast<unsigned long long>(g));
    out += ',' + kind.type + ',' + kind.fractions[p.fraction].name;
    for (double v : {p.sieve_diameter, p.volume, p.area, p.max_diameter, p.cg[0], p.cg[1], p.cg[2],
                     p.orientation[0], p.orientation[1], p.orientation[2], p.orientation[3]}) {
      out += ',';
      append_number(out, v);
    }
    const GrainContacts& c = contacts.per_grain[g];
    out += ',';
    append_number(out, static_cast<unsigned long long>(c.grains));
    out += c.floor ? ",1" : ",0";
    out += c.wall ? ",1," : ",0,";
    append_number(out, static_cast<unsigned long long>(p.stream_index));
    // The same rule and figures the report sums: in the box when any volume lies inside it.
    const double volume_in_box = analysis.grain_volume_in_box[g];
    out += volume_in_box > 0.0 ? ",1," : ",0,";
    append_number(out, volume_in_box);
    out += ',';
    append_number(out, analysis.grain_area_in_box[g]);
    const GrainShape& s = shapes.per_grain[g];
    for (double v : {s.sphericity, s.extents_mm[0], s.extents_mm[1], s.extents_mm[2], s.elongation, s.flatness}) {
      out += ',';
      append_number(out, v);
    }
    out += ',';
    if (s.convexity) append_number(out, *s.convexity);
    for (double v : {s.long_axis[0], s.long_axis[1], s.long_axis[2], s.short_axis[0], s.short_axis[1], s.short_axis[2],
                     s.long_axis_plunge_deg, s.short_axis_from_vertical_deg}) {
      out += ',';
      append_number(out, v);
    }
    out += ',';
    append_number(out, static_cast<unsigned long long>(p.layer + 1));  // from 1, as in report.json
    out += '\n';
  }
  write_file_atomically(path, out);
}

void write_profile_csv(const PorosityProfile& profile, const std::filesystem::path& path) {
  // Layered packs (y profile): a third column, the layer (from 1) the slab centre lies in.
  const bool layered = !profile.layer_tops_mm.empty();
  std::string out = std::string(axis_name(profile.axis)) + "_mm,porosity" + (layered ? ",layer\n" : "\n");
  for (std::size_t k = 0; k < profile.porosity.size(); ++k) {
    append_number(out, profile.centre_mm[k]);
    out += ',';
    append_number(out, profile.porosity[k]);
    if (layered) {
      const auto below = std::upper_bound(profile.layer_tops_mm.begin(), profile.layer_tops_mm.end(), profile.centre_mm[k]);
      out += ',';
      append_number(out, static_cast<unsigned long long>(below - profile.layer_tops_mm.begin() + 1));
    }
    out += '\n';
  }
  write_file_atomically(path, out);
}

}  // namespace s3d

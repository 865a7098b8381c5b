#include "rotation_sweep.h"

#include <algorithm>
#include <cmath>

#include "angular_arc.h"
#include "kernels/rotation_contact.h"
#include "kernels/tolerances.h"

namespace s3d {
namespace {

struct Extent {
  double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
  void grow(double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool overlaps(const Extent& o, double tol) const { return lo <= o.hi + tol && o.lo <= hi + tol; }
};

double radius(Vec3 p) { return kern::radius_xy(p); }

// Radial extent of a segment about the z axis: from its closest approach to the axis (in the xy
// projection) to its farther end (ra, rb: the ends' radii).
Extent radial_extent(Vec3 a, Vec3 b, double ra, double rb) {
  Extent e;
  const double ax = a.x, ay = a.y, dx = b.x - a.x, dy = b.y - a.y;
  const double dd = dx * dx + dy * dy;
  const double t = dd > 0.0 ? std::clamp(-(ax * dx + ay * dy) / dd, 0.0, 1.0) : 0.0;
  const double cx = ax + t * dx, cy = ay + t * dy;
  e.grow(std::sqrt(cx * cx + cy * cy));
  e.grow(ra);
  e.grow(rb);
  return e;
}

// Arcs of a triangle and a segment about the axis, from their corners' angles.
AngularArc triangle_arc(const Triangle& t, const std::vector<Vec3>&, const std::vector<double>& rad,
                        const std::vector<double>& phi, double near_axis) {
  if (rad[t.v[0]] < near_axis || rad[t.v[1]] < near_axis || rad[t.v[2]] < near_axis) return {};
  const double p[3] = {phi[t.v[0]], phi[t.v[1]], phi[t.v[2]]};
  return arc_of(p, 3);  // corners spread over half a turn or more: full (may surround the axis)
}

AngularArc segment_arc(double phi0, double phi1, double closest, double near_axis) {
  if (closest < near_axis) return {};
  const double p[2] = {phi0, phi1};
  return arc_of(p, 2);
}

// Angles are compared with this much slack (radians): the arcs only prune, the kernels decide.
constexpr double kArcSlack = 1e-6;

}  // namespace

RotationSweep::RotationSweep(const SettledStore& store, const FiniteVolumeGrid& grid,
                             const Boundary& boundary)
    : store_(store), grid_(grid), boundary_(boundary) {
  vertex_stamp_.assign(store.vertices_per_grain(), 0);
  edge_stamp_.assign(store.topology().edges.size(), 0);
  mvertex_stamp_.assign(store.vertices_per_grain(), 0);
  medge_stamp_.assign(store.topology().edges.size(), 0);
}

SweepResult RotationSweep::sweep(const FallingGrain& grain, const RotationAxis& axis, double max_angle,
                                 const ContactSet& touching) {
  ++stats_.sweeps;
  const Topology& topo = grain.topology();
  const double size = grain.spec().prototype.sieve_diameter;
  const double tol = kern::kContactRelTol * size;

  // Frame of eq. 7/8: origin at the pivot, z along the axis, x towards the CG.
  Frame f;
  f.origin = axis.origin;
  f.ez = axis.direction;
  Vec3 radial = grain.cg() - axis.origin;
  radial -= kern::dot(radial, f.ez) * f.ez;
  if (!(kern::norm(radial) > 1e-12 * size)) {
    radial = std::fabs(f.ez.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
    radial -= kern::dot(radial, f.ez) * f.ez;
  }
  f.ex = kern::normalized(radial);
  f.ey = kern::cross(f.ez, f.ex);

  // Moving grain in the frame; faces that turn outwards somewhere lead.
  mv_.resize(grain.offsets().size());
  mrad_.resize(mv_.size());
  mphi_.resize(mv_.size());
  Extent mz, mrho;
  double reach = 0.0;
  for (std::size_t i = 0; i < mv_.size(); ++i) {
    mv_[i] = f.to(grain.vertex(static_cast<std::uint32_t>(i)));
    mrad_[i] = radius(mv_[i]);
    mphi_[i] = std::atan2(mv_[i].y, mv_[i].x);
    reach = std::max(reach, kern::norm(mv_[i]));
  }
  mn_.resize(topo.triangles.size());
  lead_tri_.clear();
  lead_vertex_.clear();
  lead_edge_.clear();
  if (++stamp_ == 0) {
    std::fill(vertex_stamp_.begin(), vertex_stamp_.end(), 0);
    std::fill(edge_stamp_.begin(), edge_stamp_.end(), 0);
    std::fill(mvertex_stamp_.begin(), mvertex_stamp_.end(), 0);
    std::fill(medge_stamp_.begin(), medge_stamp_.end(), 0);
    stamp_ = 1;
  }
  const std::uint32_t moving_stamp = stamp_;
  // Features this close to the axis have no reliable angle: their arc counts as full.
  const double near_axis = 1e-6 * size;
  for (std::uint32_t t = 0; t < topo.triangles.size(); ++t) {
    const Vec3 n = f.dir(grain.normals()[t]);
    mn_[t] = n;
    const Triangle& tri = topo.triangles[t];
    double lead = -std::numeric_limits<double>::infinity();
    for (std::uint32_t k : tri.v) lead = std::max(lead, -mv_[k].y * n.x + mv_[k].x * n.y);
    if (!(lead > -tol)) continue;
    lead_tri_.push_back({t, std::min({mv_[tri.v[0]].z, mv_[tri.v[1]].z, mv_[tri.v[2]].z}),
                         std::max({mv_[tri.v[0]].z, mv_[tri.v[1]].z, mv_[tri.v[2]].z}),
                         triangle_arc(tri, mv_, mrad_, mphi_, near_axis)});
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = tri.v[k];
      if (mvertex_stamp_[v] != moving_stamp) {
        mvertex_stamp_[v] = moving_stamp;
        lead_vertex_.push_back(v);
        mz.grow(mv_[v].z);
        mrho.grow(mrad_[v]);
      }
      const std::uint32_t e = topo.triangle_edges[t][k];
      if (medge_stamp_[e] != moving_stamp) {
        medge_stamp_[e] = moving_stamp;
        const Edge& edge = topo.edges[e];
        const Vec3 a = mv_[edge.v[0]], b = mv_[edge.v[1]];
        const Extent r = radial_extent(a, b, mrad_[edge.v[0]], mrad_[edge.v[1]]);
        lead_edge_.push_back({edge.v[0], edge.v[1], std::min(a.z, b.z), std::max(a.z, b.z), r.lo, r.hi,
                              segment_arc(mphi_[edge.v[0]], mphi_[edge.v[1]], r.lo, near_axis)});
      }
    }
  }
  mrho.lo = 0.0;  // faces between leading vertices come closer to the axis than their corners
  vertex_bins_.reset(mz.lo, mz.hi, lead_vertex_.size());
  for (std::uint32_t i = 0; i < lead_vertex_.size(); ++i) {
    const double z = mv_[lead_vertex_[i]].z;
    vertex_bins_.add(i, z, z);
  }
  tri_bins_.reset(mz.lo, mz.hi, lead_tri_.size());
  for (std::uint32_t i = 0; i < lead_tri_.size(); ++i) tri_bins_.add(i, lead_tri_[i].zlo, lead_tri_[i].zhi);
  edge_bins_.reset(mz.lo, mz.hi, lead_edge_.size());
  for (std::uint32_t i = 0; i < lead_edge_.size(); ++i) edge_bins_.add(i, lead_edge_[i].zlo, lead_edge_[i].zhi);

  SweepResult best;
  best.angle = max_angle;
  bool found = false;
  auto take = [&](const kern::RotationHit& h, ContactKind kind, std::uint32_t other) {
    if (h.angle < best.angle || (!found && h.angle <= best.angle)) {
      best.angle = h.angle;
      best.kind = kind;
      best.other = other;
      found = true;
    }
  };

  // Floor and side walls (planes n . x = c, in the frame n' . x' = c - n . origin).
  auto planes = [&](Vec3 n, double c, ContactKind kind, std::uint32_t other) {
    const Vec3 nf = f.dir(n);
    const double cf = c - kern::dot(n, f.origin);
    for (std::uint32_t v : lead_vertex_) take(kern::rotation_point_plane(mv_[v], nf, cf, 1.0, best.angle), kind, other);
  };
  planes({0, 1, 0}, boundary_.floor_y(), ContactKind::floor, 0);
  if (boundary_.has_walls())
    for (int k = 0; k < 4; ++k)
      planes(boundary_.wall_normal(k), boundary_.wall_offset(k), ContactKind::wall, std::uint32_t(k));

  // Settled grains within the sphere the grain sweeps.
  const Aabb ball = Aabb{axis.origin, axis.origin}.expanded(reach + tol);
  candidates_.clear();
  grid_.query(ball, store_, candidates_);
  stats_.candidate_grains += candidates_.size();
  std::stable_partition(candidates_.begin(), candidates_.end(), [&](const CandidateGrain& c) {
    return std::any_of(touching.begin(), touching.end(),
                       [&](const Contact& t) { return t.kind == ContactKind::grain && t.other == c.id; });
  });
  const std::uint32_t per = store_.triangles_per_patch();
  sv_.resize(store_.vertices_per_grain());
  srad_.resize(store_.vertices_per_grain());
  sphi_.resize(store_.vertices_per_grain());
  if (ready_.size() != store_.vertices_per_grain()) ready_.assign(store_.vertices_per_grain(), 0);
  for (const CandidateGrain& c : candidates_) {
    const std::uint32_t g = c.id;
    const Vec3 o = c.offset;
    ++stamp_;
    // Settled vertices are taken into the frame when first needed.
    auto vertex = [&](std::uint32_t i) {
      if (ready_[i] != stamp_) {
        ready_[i] = stamp_;
        sv_[i] = f.to(store_.vertex(g, i) + o);
        srad_[i] = radius(sv_[i]);
        sphi_[i] = std::atan2(sv_[i].y, sv_[i].x);
      }
    };
    for (std::uint32_t p = 0; p < store_.patches_per_grain(); ++p) {
      // The grain sweeps a cylinder about the axis: axial range mz, radius up to mrho.hi. A patch
      // can only be met if its bounding sphere reaches into that cylinder.
      const Aabb pb = store_.patch_bounds(g, p).translated(o);
      if (!pb.overlaps(ball)) continue;
      const Vec3 centre = f.to(0.5 * (pb.lo + pb.hi));
      const double r = 0.5 * kern::norm(pb.hi - pb.lo) + tol;
      if (centre.z + r < mz.lo || centre.z - r > mz.hi || radius(centre) - r > mrho.hi) continue;
      for (std::uint32_t st = p * per; st < (p + 1) * per; ++st) {
        const Triangle& tri = topo.triangles[st];
        vertex(tri.v[0]);
        vertex(tri.v[1]);
        vertex(tri.v[2]);
        const Vec3 a = sv_[tri.v[0]], b = sv_[tri.v[1]], d = sv_[tri.v[2]];
        Extent tz;
        tz.grow(a.z);
        tz.grow(b.z);
        tz.grow(d.z);
        if (!tz.overlaps(mz, tol)) continue;
        // Can the turning grain move into this face anywhere? (v . n linear over the face.)
        const Vec3 n = f.dir(store_.normal(g, st));
        const double into = std::min({-a.y * n.x + a.x * n.y, -b.y * n.x + b.x * n.y, -d.y * n.x + d.x * n.y});
        if (!(into < tol)) continue;
        const double tri_rho = std::max({srad_[tri.v[0]], srad_[tri.v[1]], srad_[tri.v[2]]});
        const AngularArc tri_arc = triangle_arc(tri, sv_, srad_, sphi_, near_axis);
        // Moving vertices against this face.
        vertex_bins_.visit(tz.lo - tol, tz.hi + tol, [&](std::uint32_t i) {
          const std::uint32_t v = lead_vertex_[i];
          const Vec3 pv = mv_[v];
          if (pv.z < tz.lo - tol || pv.z > tz.hi + tol || mrad_[v] > tri_rho + tol) return;
          if (mrad_[v] >= near_axis && arc_gap(point_arc(mphi_[v]), tri_arc) > best.angle + kArcSlack) return;
          ++stats_.point_triangle_pairs;
          take(kern::rotation_point_triangle(pv, a, b, d, 1.0, best.angle), ContactKind::grain, g);
        });
        // Its vertices against the leading moving faces (the vertex turns the other way
        // relative to them), and its edges against the leading moving edges.
        for (int k = 0; k < 3; ++k) {
          const std::uint32_t sv = tri.v[k];
          if (vertex_stamp_[sv] != stamp_) {
            vertex_stamp_[sv] = stamp_;
            const Vec3 q = sv_[sv];
            if (q.z >= mz.lo - tol && q.z <= mz.hi + tol && srad_[sv] <= mrho.hi + tol) {
              const AngularArc q_arc = srad_[sv] < near_axis ? AngularArc{} : point_arc(sphi_[sv]);
              tri_bins_.visit(q.z - tol, q.z + tol, [&](std::uint32_t i) {
                const LeadTriangle& lt = lead_tri_[i];
                if (q.z < lt.zlo - tol || q.z > lt.zhi + tol) return;
                if (arc_gap(lt.arc, q_arc) > best.angle + kArcSlack) return;
                const Triangle& m = topo.triangles[lt.id];
                const Vec3 ma = mv_[m.v[0]], mb = mv_[m.v[1]], mc = mv_[m.v[2]];
                ++stats_.triangle_point_pairs;
                take(kern::rotation_point_triangle(q, ma, mb, mc, -1.0, best.angle), ContactKind::grain, g);
              });
            }
          }
          const std::uint32_t se = topo.triangle_edges[st][k];
          if (edge_stamp_[se] != stamp_) {
            edge_stamp_[se] = stamp_;
            const Edge& e = topo.edges[se];
            const Vec3 n0 = sv_[e.v[0]], n1 = sv_[e.v[1]];
            Extent ez;
            ez.grow(n0.z);
            ez.grow(n1.z);
            if (!ez.overlaps(mz, tol)) continue;
            const Extent er = radial_extent(n0, n1, srad_[e.v[0]], srad_[e.v[1]]);
            if (!er.overlaps(mrho, tol)) continue;
            const Vec3 bn = f.dir(store_.normal(g, e.tri[0]) + store_.normal(g, e.tri[1]));
            const AngularArc e_arc = segment_arc(sphi_[e.v[0]], sphi_[e.v[1]], er.lo, near_axis);
            edge_bins_.visit(ez.lo - tol, ez.hi + tol, [&](std::uint32_t i) {
              const LeadEdge& me = lead_edge_[i];
              if (me.zlo > ez.hi + tol || ez.lo > me.zhi + tol) return;
              if (me.rlo > er.hi + tol || er.lo > me.rhi + tol) return;
              if (arc_gap(me.arc, e_arc) > best.angle + kArcSlack) return;
              ++stats_.edge_edge_pairs;
              take(kern::rotation_edge_edge(mv_[me.v0], mv_[me.v1], n0, n1, bn, 1.0, best.angle),
                   ContactKind::grain, g);
            });
          }
        }
      }
    }
  }
  if (log_) {
    // What could change this result: a grain in the region the grain sweeps up to the angle found
    // (every point moves at most reach x angle), not everywhere in the query sphere.
    Aabb swept;
    for (std::size_t i = 0; i < mv_.size(); ++i) swept.grow(grain.vertex(static_cast<std::uint32_t>(i)));
    log_->push_back(swept.expanded(reach * std::min(best.angle, 2.0) + tol));
  }
  if (!found) best.angle = std::numeric_limits<double>::infinity();
  return best;
}

}  // namespace s3d

#include "rotation_sweep.h"

#include <algorithm>
#include <cmath>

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

double radius(Vec3 p) { return std::hypot(p.x, p.y); }

// Radial extent of a segment about the z axis: from its closest approach to the axis (in the xy
// projection) to its farther end.
Extent radial_extent(Vec3 a, Vec3 b) {
  Extent e;
  const double ax = a.x, ay = a.y, dx = b.x - a.x, dy = b.y - a.y;
  const double dd = dx * dx + dy * dy;
  const double t = dd > 0.0 ? std::clamp(-(ax * dx + ay * dy) / dd, 0.0, 1.0) : 0.0;
  e.grow(std::hypot(ax + t * dx, ay + t * dy));
  e.grow(radius(a));
  e.grow(radius(b));
  return e;
}

}  // namespace

RotationSweep::RotationSweep(const SettledStore& store, const FiniteVolumeGrid& grid,
                             const Boundary& boundary)
    : store_(store), grid_(grid), boundary_(boundary) {
  vertex_stamp_.assign(store.vertices_per_grain(), 0);
  edge_stamp_.assign(store.topology().edges.size(), 0);
  mvertex_stamp_.assign(store.vertices_per_grain(), 0);
  medge_stamp_.assign(store.topology().edges.size(), 0);
}

SweepResult RotationSweep::sweep(const FallingGrain& grain, const RotationAxis& axis, double max_angle) {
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
  Extent mz, mrho;
  double reach = 0.0;
  for (std::size_t i = 0; i < mv_.size(); ++i) {
    mv_[i] = f.to(grain.vertex(static_cast<std::uint32_t>(i)));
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
  for (std::uint32_t t = 0; t < topo.triangles.size(); ++t) {
    const Vec3 n = f.dir(grain.normals()[t]);
    mn_[t] = n;
    const Triangle& tri = topo.triangles[t];
    double lead = -std::numeric_limits<double>::infinity();
    for (std::uint32_t k : tri.v) lead = std::max(lead, -mv_[k].y * n.x + mv_[k].x * n.y);
    if (!(lead > -tol)) continue;
    lead_tri_.push_back(t);
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = tri.v[k];
      if (mvertex_stamp_[v] != moving_stamp) {
        mvertex_stamp_[v] = moving_stamp;
        lead_vertex_.push_back(v);
        mz.grow(mv_[v].z);
        mrho.grow(radius(mv_[v]));
      }
      const std::uint32_t e = topo.triangle_edges[t][k];
      if (medge_stamp_[e] != moving_stamp) {
        medge_stamp_[e] = moving_stamp;
        lead_edge_.push_back(e);
      }
    }
  }
  mrho.lo = 0.0;  // faces between leading vertices come closer to the axis than their corners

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
  const std::uint32_t per = store_.triangles_per_patch();
  sv_.resize(store_.vertices_per_grain());
  for (const CandidateGrain& c : candidates_) {
    const std::uint32_t g = c.id;
    const Vec3 o = c.offset;
    bool transformed = false;
    ++stamp_;
    for (std::uint32_t p = 0; p < store_.patches_per_grain(); ++p) {
      if (!store_.patch_bounds(g, p).translated(o).overlaps(ball)) continue;
      if (!transformed) {
        for (std::uint32_t i = 0; i < store_.vertices_per_grain(); ++i) sv_[i] = f.to(store_.vertex(g, i) + o);
        transformed = true;
      }
      for (std::uint32_t st = p * per; st < (p + 1) * per; ++st) {
        const Triangle& tri = topo.triangles[st];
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
        const double tri_rho = std::max({radius(a), radius(b), radius(d)});
        // Moving vertices against this face.
        for (std::uint32_t v : lead_vertex_) {
          const Vec3 pv = mv_[v];
          if (pv.z < tz.lo - tol || pv.z > tz.hi + tol || radius(pv) > tri_rho + tol) continue;
          ++stats_.point_triangle_pairs;
          take(kern::rotation_point_triangle(pv, a, b, d, 1.0, best.angle), ContactKind::grain, g);
        }
        // Its vertices against the leading moving faces (the vertex turns the other way
        // relative to them), and its edges against the leading moving edges.
        for (int k = 0; k < 3; ++k) {
          const std::uint32_t sv = tri.v[k];
          if (vertex_stamp_[sv] != stamp_) {
            vertex_stamp_[sv] = stamp_;
            const Vec3 q = sv_[sv];
            if (q.z >= mz.lo - tol && q.z <= mz.hi + tol && radius(q) <= mrho.hi + tol) {
              for (std::uint32_t mt : lead_tri_) {
                const Triangle& m = topo.triangles[mt];
                const Vec3 ma = mv_[m.v[0]], mb = mv_[m.v[1]], mc = mv_[m.v[2]];
                if (q.z < std::min({ma.z, mb.z, mc.z}) - tol || q.z > std::max({ma.z, mb.z, mc.z}) + tol)
                  continue;
                ++stats_.triangle_point_pairs;
                take(kern::rotation_point_triangle(q, ma, mb, mc, -1.0, best.angle), ContactKind::grain, g);
              }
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
            const Extent er = radial_extent(n0, n1);
            if (!er.overlaps(mrho, tol)) continue;
            const Vec3 bn = f.dir(store_.normal(g, e.tri[0]) + store_.normal(g, e.tri[1]));
            for (std::uint32_t me : lead_edge_) {
              const Edge& m = topo.edges[me];
              const Vec3 m0 = mv_[m.v[0]], m1 = mv_[m.v[1]];
              Extent mez;
              mez.grow(m0.z);
              mez.grow(m1.z);
              if (!mez.overlaps(ez, tol)) continue;
              if (!radial_extent(m0, m1).overlaps(er, tol)) continue;
              ++stats_.edge_edge_pairs;
              take(kern::rotation_edge_edge(m0, m1, n0, n1, bn, 1.0, best.angle), ContactKind::grain, g);
            }
          }
        }
      }
    }
  }
  if (!found) best.angle = std::numeric_limits<double>::infinity();
  return best;
}

}  // namespace s3d

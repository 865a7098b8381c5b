#include "contact_finder.h"

#include <cmath>

#include "kernel_choice.h"
#include "kernels/box_overlap.h"
#include "kernels/edge_normal.h"
#include "kernels/proximity.h"
#include "kernels/tolerances.h"
#include "kernels/triangle_touch.h"

namespace s3d {
namespace {

// Below this many moving triangles near a settled grain the box tests run one by one.
constexpr std::size_t kBatchedBoxes = 24;

Aabb intersection(const Aabb& a, const Aabb& b) {
  return {{std::max(a.lo.x, b.lo.x), std::max(a.lo.y, b.lo.y), std::max(a.lo.z, b.lo.z)},
          {std::min(a.hi.x, b.hi.x), std::min(a.hi.y, b.hi.y), std::min(a.hi.z, b.hi.z)}};
}

}  // namespace

ContactFinder::ContactFinder(GridView& view, const Boundary& boundary, KernelVariant kernels)
    : view_(view), store_(view.store()), boundary_(boundary), batched_(is_batched(kernels)), isa_(isa_of(kernels)) {}

void ContactFinder::add(ContactSet& raw, Vec3 point, Vec3 normal, ContactKind kind,
                        std::uint32_t other, bool normal_moves) const {
  raw.push_back({point, kern::normalized(normal), kind, other, normal_moves});
}

// Stage 1: the moving grain in world coordinates, its triangles' boxes (grown by the tolerance)
// and their patch boxes, as in the settled store.
void ContactFinder::prepare_moving(const FallingGrain& grain) {
  const Topology& topo = grain.topology();
  grain.world_vertices(world_);
  bounds_ = Aabb{};
  for (const Vec3& v : world_) bounds_.grow(v);
  const std::uint32_t per = triangles_per_patch(topo.triangles.size());
  moving_per_patch_ = per;
  tri_box_.resize(topo.triangles.size());
  patch_box_.assign((topo.triangles.size() + per - 1) / per, Aabb{});
  for (std::size_t t = 0; t < topo.triangles.size(); ++t) {
    Aabb b;
    for (std::uint32_t k : topo.triangles[t].v) b.grow(world_[k]);
    tri_box_[t] = b.expanded(tol_);
    patch_box_[t / per].grow(tri_box_[t]);
  }
}

// Stage 2: vertices on the floor and the side walls.
void ContactFinder::find_planes(TouchingPairs& pairs) {
  using PairKind = TouchingPair::Kind;
  if (bounds_.lo.y <= boundary_.floor_y() + tol_) {
    for (std::uint32_t i = 0; i < world_.size(); ++i) {
      const Vec3 v = world_[i];
      if (v.y > boundary_.floor_y() + tol_) continue;
      add(raw_, v, {0, 1, 0}, ContactKind::floor, 0, false);
      pairs.push_back({PairKind::vertex_plane, i, 0, {v.x, boundary_.floor_y(), v.z}, {}, {0, 1, 0}});
    }
  }
  if (boundary_.has_walls()) {
    for (int k = 0; k < 4; ++k) {
      const Vec3 n = boundary_.wall_normal(k);
      const double c = boundary_.wall_offset(k);
      // The grain's box corner nearest the wall: if even it is clear (by twice the tolerance,
      // far above rounding), so is every vertex. The usual case: most grains touch no wall.
      const Vec3 nearest{n.x >= 0.0 ? bounds_.lo.x : bounds_.hi.x, n.y >= 0.0 ? bounds_.lo.y : bounds_.hi.y,
                         n.z >= 0.0 ? bounds_.lo.z : bounds_.hi.z};
      if (kern::dot(n, nearest) > c + 2.0 * tol_) continue;
      for (std::uint32_t i = 0; i < world_.size(); ++i) {
        const Vec3 v = world_[i];
        if (kern::dot(n, v) > c + tol_) continue;
        add(raw_, v, n, ContactKind::wall, std::uint32_t(k), false);
        pairs.push_back({PairKind::vertex_plane, i, 0, v - (kern::dot(n, v) - c) * n, {}, n});
      }
    }
  }
}

// Stage 3: one settled grain. Only the region where its box and the moving grain's (grown by the
// tolerance) overlap can hold a touching pair, so only moving triangles whose box meets that
// region are paired with its triangles; each pair gets the exact test of kernels/triangle_touch.h,
// which gives the contacts in the order an all-pairs loop would.
//
// The moving triangles whose boxes meet the region, with their boxes as columns for the batched
// box test; listed without a branch per box (which meet is unpredictable). The buffers only grow:
// the count says how much of them this grain uses.
std::size_t ContactFinder::gather_near(std::uint32_t moving_triangles, const Aabb& region) {
  if (near_.size() < moving_triangles) {
    near_.resize(moving_triangles);
    for (auto& column : near_box_) column.resize(moving_triangles);
    near_hit_.resize(moving_triangles);
    hit_.resize(moving_triangles);
  }
  std::size_t near_count = 0;
  for (std::uint32_t mp = 0; mp < patch_box_.size(); ++mp) {
    if (!patch_box_[mp].overlaps(region)) continue;
    for (std::uint32_t mt = mp * moving_per_patch_, end = std::min(moving_triangles, (mp + 1) * moving_per_patch_);
         mt < end; ++mt) {
      const Aabb& b = tri_box_[mt];
      near_[near_count] = mt;
      near_box_[0][near_count] = b.lo.x;
      near_box_[1][near_count] = b.lo.y;
      near_box_[2][near_count] = b.lo.z;
      near_box_[3][near_count] = b.hi.x;
      near_box_[4][near_count] = b.hi.y;
      near_box_[5][near_count] = b.hi.z;
      near_count += b.overlaps(region);
    }
  }
  return near_count;
}

// The near moving triangles whose boxes meet box sb, as positions in near_ listed in hit_ in
// ascending order (the order of the contacts): batched box tests, or one by one with the
// reference kernels and for short lists (where the batch's set-up costs more than it saves).
std::size_t ContactFinder::overlapping_near(const Aabb& sb, std::size_t near_count) {
  std::size_t hits = 0;
  if (batched_ && near_count >= kBatchedBoxes) {
    const kern::BoxColumns near_boxes{near_box_[0].data(), near_box_[1].data(), near_box_[2].data(),
                                      near_box_[3].data(), near_box_[4].data(), near_box_[5].data()};
    const double lo[3] = {sb.lo.x, sb.lo.y, sb.lo.z}, hi[3] = {sb.hi.x, sb.hi.y, sb.hi.z};
    kern::boxes_overlapping(near_boxes, near_count, lo, hi, near_hit_.data(), isa_);
    for (std::size_t i = 0; i < near_count; ++i) {
      hit_[hits] = static_cast<std::uint32_t>(i);
      hits += near_hit_[i] != 0.0;
    }
  } else {
    for (std::size_t i = 0; i < near_count; ++i) {
      hit_[hits] = static_cast<std::uint32_t>(i);
      hits += tri_box_[near_[i]].overlaps(sb);
    }
  }
  return hits;
}

void ContactFinder::find_grain(const FallingGrain& grain, const CandidateGrain& c, TouchingPairs& pairs) {
  using PairKind = TouchingPair::Kind;
  using Touch = kern::TouchPoint::Kind;
  const Topology& topo = grain.topology();  // the moving grain's
  const std::uint32_t g = c.id;
  const Vec3 o = c.offset;
  const Aabb reach = bounds_.expanded(tol_);
  const Aabb region = intersection(store_.grain(g).bounds.translated(o), reach);
  if (region.lo.x > region.hi.x || region.lo.y > region.hi.y || region.lo.z > region.hi.z) return;
  const GrainView gv = store_.view(g);
  const Topology& stopo = gv.mesh();  // the settled grain's
  const std::size_t near_count = gather_near(static_cast<std::uint32_t>(topo.triangles.size()), region);
  if (near_count == 0) return;
  ++stats_.visited_grains;
  // The settled grain's vertices (at its periodic image) as they are needed.
  if (settled_.size() != store_.max_vertices()) {
    settled_.resize(store_.max_vertices());
    settled_seen_.assign(store_.max_vertices());
  }
  settled_seen_.next();
  auto vertex = [&](std::uint32_t i) {
    if (settled_seen_.mark(i)) settled_[i] = gv.vertex(i) + o;
    return settled_[i];
  };
  const std::uint32_t per = gv.topology->triangles_per_patch;
  const auto settled_triangles = static_cast<std::uint32_t>(stopo.triangles.size());
  kern::TriangleTouches touches;
  for (std::uint32_t p = 0; p < gv.topology->patches; ++p) {
    if (!gv.patch_bounds[p].translated(o).overlaps(region)) continue;
    for (std::uint32_t st = p * per, end = std::min(settled_triangles, (p + 1) * per); st < end; ++st) {
      const Triangle& tri = stopo.triangles[st];
      const Vec3 f[3] = {vertex(tri.v[0]), vertex(tri.v[1]), vertex(tri.v[2])};
      Aabb sb;
      for (const Vec3& v : f) sb.grow(v);
      if (!sb.overlaps(region)) continue;
      const Aabb sbt = sb.expanded(tol_);
      const Vec3 sn = gv.normal(st);
      const std::size_t hits = overlapping_near(sb, near_count);
      for (std::size_t h = 0; h < hits; ++h) {
        const std::uint32_t mt = near_[hit_[h]];
        const Triangle& mtri = topo.triangles[mt];
        const Vec3 m[3] = {world_[mtri.v[0]], world_[mtri.v[1]], world_[mtri.v[2]]};
        const Vec3 mn = grain.normals()[mt];
        ++stats_.bounded_pairs;
        if (!kern::triangle_touches(m, f, mn, sn, {tri_box_[mt].lo, tri_box_[mt].hi}, {sbt.lo, sbt.hi},
                                    topo.triangle_edge_corners[mt], stopo.triangle_edge_corners[st], tol_, touches))
          continue;
        ++stats_.exact_pairs;
        for (int k = 0; k < touches.count; ++k) {
          const kern::TouchPoint& t = touches.at[k];
          if (t.kind == Touch::moving_corner) {
            add(raw_, t.point, sn, ContactKind::grain, g, false);
            pairs.push_back({PairKind::vertex_plane, mtri.v[t.moving], 0, f[0], {}, sn});
          } else if (t.kind == Touch::fixed_corner) {
            add(raw_, t.point, -1.0 * mn, ContactKind::grain, g, true);
            pairs.push_back({PairKind::plane_vertex, mt, 0, f[t.fixed], {}, {}});
          } else {
            // Normal across both edges, out of the settled solid (as the drop's post-selection).
            const EdgeCorners s_ends = stopo.triangle_edge_corners[st][t.fixed];
            const EdgeCorners m_ends = topo.triangle_edge_corners[mt][t.moving];
            const Vec3 s0 = f[s_ends.first], s1 = f[s_ends.second], m0 = m[m_ends.first], m1 = m[m_ends.second];
            const Edge& se = stopo.edges[stopo.triangle_edges[st][t.fixed]];
            const Edge& me = topo.edges[topo.triangle_edges[mt][t.moving]];
            const Vec3 outward = gv.normal(se.tri[0]) + gv.normal(se.tri[1]);
            const Vec3 s10 = s1 - s0;
            const Vec3 n = kern::edge_contact_normal(m1 - m0, s10, outward, kern::norm(m1 - m0), kern::norm(s10));
            add(raw_, t.point, n, ContactKind::grain, g, false);
            pairs.push_back({PairKind::edge_edge, me.v[0], me.v[1], s0, s1, outward});
          }
        }
      }
    }
  }
}

// Stage 4: one contact per touching spot. Raw contacts closer than the merge radius to a kept
// one (same obstacle) join it; the normal becomes the mean of the members' normals (at a vertex
// or an edge of the obstacle, between its faces' normals).
void ContactFinder::merge(double size, ContactSet& out) {
  const double radius = kern::kContactMergeRel * size;
  normal_sum_.clear();
  for (const Contact& c : raw_) {
    bool merged = false;
    for (std::size_t k = 0; k < out.size(); ++k) {
      if (out[k].kind != c.kind || out[k].other != c.other) continue;
      if (kern::norm2(out[k].point - c.point) > radius * radius) continue;
      normal_sum_[k] += c.normal;
      out[k].normal_moves = out[k].normal_moves && c.normal_moves;
      merged = true;
      break;
    }
    if (!merged) {
      out.push_back(c);
      normal_sum_.push_back(c.normal);
    }
  }
  for (std::size_t k = 0; k < out.size(); ++k) {
    const Vec3 n = kern::normalized(normal_sum_[k]);
    if (kern::norm2(n) > 0.0) out[k].normal = n;
  }
}

void ContactFinder::find(const FallingGrain& grain, ContactSet& out, TouchingPairs& pairs) {
  out.clear();
  pairs.clear();
  raw_.clear();
  ++stats_.searches;
  const double size = grain.spec().prototype.sieve_diameter;
  tol_ = kern::kContactRelTol * size;
  prepare_moving(grain);
  find_planes(pairs);
  const Aabb reach = bounds_.expanded(tol_);
  candidates_.clear();
  view_.query(reach, candidates_);
  stats_.candidate_grains += candidates_.size();
  for (const CandidateGrain& c : candidates_) find_grain(grain, c, pairs);
  merge(size, out);
}

}  // namespace s3d

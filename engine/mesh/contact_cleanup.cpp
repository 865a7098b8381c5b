#include "contact_cleanup.h"

#include <tetgen.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <stdexcept>
#include <string>
#include <tuple>
#include <unordered_map>
#include <unordered_set>

#include "kernels/proximity.h"

namespace s3d {
namespace {

using kern::cross;
using kern::dot;
using kern::norm;
using kern::norm2;

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

std::uint64_t edge_key(std::uint32_t a, std::uint32_t b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(a) << 32) | b;
}

std::uint64_t cell_key(std::int64_t x, std::int64_t y, std::int64_t z) {
  constexpr std::int64_t kOffset = 1 << 20;
  return (static_cast<std::uint64_t>(x + kOffset) << 42) |
         (static_cast<std::uint64_t>(y + kOffset) << 21) | static_cast<std::uint64_t>(z + kOffset);
}

// ---------------------------------------------------------------------------------------------
// Geometry

// Closest points (kernels/proximity.h, the same routines the contact finder uses).
Vec3 closest_on_triangle(Vec3 p, Vec3 a, Vec3 b, Vec3 c) { return kern::closest_point_triangle(p, a, b, c).point; }
Vec3 closest_on_segment(Vec3 p, Vec3 a, Vec3 b) { return kern::closest_point_segment(p, a, b); }
// Parallel segments give s = 0: their near ends are then nodes near an edge, which the node pass
// handles.
using SegmentPair = kern::ClosestSegments;
SegmentPair closest_segments(Vec3 p1, Vec3 q1, Vec3 p2, Vec3 q2) { return kern::closest_points_segments(p1, q1, p2, q2); }

// Sign of the volume of a, b, c, d, exactly (Shewchuk's adaptive predicate, as TetGen has it; set
// up by clean_contacts): near-coplanar faces, the normal case at flat contacts, are told apart
// as TetGen will tell them apart.
double orient(Vec3 a, Vec3 b, Vec3 c, Vec3 d) {
  double pa[3] = {a.x, a.y, a.z}, pb[3] = {b.x, b.y, b.z}, pc[3] = {c.x, c.y, c.z}, pd[3] = {d.x, d.y, d.z};
  return -orient3d(pa, pb, pc, pd);
}

// Does segment p-q pass through the interior of triangle a, b, c (strictly)?
bool crosses(Vec3 p, Vec3 q, Vec3 a, Vec3 b, Vec3 c) {
  const double s1 = orient(a, b, c, p), s2 = orient(a, b, c, q);
  if (!((s1 > 0.0 && s2 < 0.0) || (s1 < 0.0 && s2 > 0.0))) return false;
  const double t1 = orient(p, q, a, b), t2 = orient(p, q, b, c), t3 = orient(p, q, c, a);
  return (t1 > 0.0 && t2 > 0.0 && t3 > 0.0) || (t1 < 0.0 && t2 < 0.0 && t3 < 0.0);
}

double segment_triangle_distance(Vec3 p, Vec3 q, Vec3 a, Vec3 b, Vec3 c) {
  if (crosses(p, q, a, b, c)) return 0.0;
  double d = std::min(norm(closest_on_triangle(p, a, b, c) - p), norm(closest_on_triangle(q, a, b, c) - q));
  for (const auto& [e0, e1] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}}) {
    const SegmentPair sp = closest_segments(p, q, e0, e1);
    d = std::min(d, norm(sp.on_first - sp.on_second));
  }
  return d;
}

// A triangle with its node ids, so that shared nodes are known.
struct Tri {
  std::array<std::uint32_t, 3> id;
  std::array<Vec3, 3> p;
};

// Would TetGen see these two facets as meeting other than in shared nodes and edges? Closer
// than eps (mm) counts as meeting, and so does touching at a shared node at an angle below
// angle_eps (rad), or folding onto each other at a shared edge. The same three nodes the other
// way round are one contact face in the making: no conflict.
bool conflict(const Tri& s, const Tri& t, double eps, double angle_eps) {
  // Boxes further apart than eps: no conflict (most pairs a query finds).
  for (int axis = 0; axis < 3; ++axis) {
    auto get = [axis](const Vec3& p) { return axis == 0 ? p.x : axis == 1 ? p.y : p.z; };
    const double s_lo = std::min({get(s.p[0]), get(s.p[1]), get(s.p[2])}),
                 s_hi = std::max({get(s.p[0]), get(s.p[1]), get(s.p[2])}),
                 t_lo = std::min({get(t.p[0]), get(t.p[1]), get(t.p[2])}),
                 t_hi = std::max({get(t.p[0]), get(t.p[1]), get(t.p[2])});
    if (s_lo > t_hi + eps || t_lo > s_hi + eps) return false;
  }
  int shared = 0, si[3], ti[3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (s.id[i] == t.id[j]) {
        si[shared] = i;
        ti[shared] = j;
        ++shared;
      }
  if (shared == 3) {
    // One face both ways round is a contact face in the making; the same way round, overlap.
    for (int k = 0; k < 3; ++k)
      if (t.id[k] == s.id[0] && t.id[(k + 1) % 3] == s.id[1]) return true;
    return false;
  }
  if (shared == 0) {
    for (int k = 0; k < 3; ++k) {
      if (segment_triangle_distance(s.p[k], s.p[(k + 1) % 3], t.p[0], t.p[1], t.p[2]) < eps) return true;
      if (segment_triangle_distance(t.p[k], t.p[(k + 1) % 3], s.p[0], s.p[1], s.p[2]) < eps) return true;
    }
    return false;
  }
  if (shared == 1) {
    const int i = si[0], j = ti[0];
    const Vec3 p = s.p[i];
    if (segment_triangle_distance(s.p[(i + 1) % 3], s.p[(i + 2) % 3], t.p[0], t.p[1], t.p[2]) < eps) return true;
    if (segment_triangle_distance(t.p[(j + 1) % 3], t.p[(j + 2) % 3], s.p[0], s.p[1], s.p[2]) < eps) return true;
    // Tangent at p: a point on one triangle's edge next to p, about on the other triangle.
    double near = std::numeric_limits<double>::infinity();
    for (int k = 1; k < 3; ++k) {
      near = std::min(near, norm(s.p[(i + k) % 3] - p));
      near = std::min(near, norm(t.p[(j + k) % 3] - p));
    }
    const double l = 0.5 * near;
    for (int k = 1; k < 3; ++k) {
      const Vec3 x = p + (l / norm(s.p[(i + k) % 3] - p)) * (s.p[(i + k) % 3] - p);
      if (norm(closest_on_triangle(x, t.p[0], t.p[1], t.p[2]) - x) < angle_eps * l) return true;
      const Vec3 y = p + (l / norm(t.p[(j + k) % 3] - p)) * (t.p[(j + k) % 3] - p);
      if (norm(closest_on_triangle(y, s.p[0], s.p[1], s.p[2]) - y) < angle_eps * l) return true;
    }
    return false;
  }
  // Shared edge: the two triangles meet elsewhere only when folded onto each other.
  const int oi = 3 - si[0] - si[1], oj = 3 - ti[0] - ti[1];
  const Vec3 p = s.p[si[0]], e = kern::normalized(s.p[si[1]] - p);
  const Vec3 ua = (s.p[oi] - p) - dot(s.p[oi] - p, e) * e;
  const Vec3 ub = (t.p[oj] - p) - dot(t.p[oj] - p, e) * e;
  return std::atan2(norm(cross(ua, ub)), dot(ua, ub)) < angle_eps;
}

// ---------------------------------------------------------------------------------------------
// The surface complex

struct Face {
  std::array<std::uint32_t, 3> v;
  std::int32_t in, out;  // counter-clockwise seen from `out`
  bool alive;
};

// Faces by grid cell, each registered in every cell its box (padded by how far nodes may still
// move plus the largest query radius) touches, so a query looks at the cells of its own box only.
class FaceGrid {
 public:
  FaceGrid(double cell, double pad) : inv_cell_(1.0 / cell), pad_(pad) {}

  void insert(std::uint32_t face, Vec3 lo, Vec3 hi) {
    for_cells(lo - Vec3{pad_, pad_, pad_}, hi + Vec3{pad_, pad_, pad_},
              [&](std::uint64_t key) { cells_[key].push_back(face); });
  }
  template <class Fn>
  void visit(Vec3 lo, Vec3 hi, Fn&& fn) const {
    for_cells(lo, hi, [&](std::uint64_t key) {
      const auto it = cells_.find(key);
      if (it != cells_.end())
        for (std::uint32_t f : it->second) fn(f);
    });
  }

 private:
  template <class Fn>
  void for_cells(Vec3 lo, Vec3 hi, Fn&& fn) const {
    const auto cell = [&](double x) { return static_cast<std::int64_t>(std::floor(x * inv_cell_)); };
    const std::int64_t x0 = cell(lo.x), x1 = cell(hi.x), y0 = cell(lo.y), y1 = cell(hi.y),
                       z0 = cell(lo.z), z1 = cell(hi.z);
    for (std::int64_t x = x0; x <= x1; ++x)
      for (std::int64_t y = y0; y <= y1; ++y)
        for (std::int64_t z = z0; z <= z1; ++z) fn(cell_key(x, y, z));
  }

  double inv_cell_, pad_;
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> cells_;
};

// The grains' surfaces as one complex of faces over shared nodes. Every operation keeps every
// grain's surface closed and consistently oriented: a face split or an edge split replaces faces
// by faces covering the same triangles, for every grain that has them. Each change is made in a
// transaction that is checked before it is kept: if any new face meets another face in a way the
// faces it replaced did not (a crossing, a touch, a fold), the change is undone.
class Complex {
 public:
  Complex(const Pack& pack, double radius);

  void clean_up_contacts();
  void merge_coincident_faces();
  CleanSurfaces result(const Pack& pack) const;

 private:
  // --- bookkeeping ---
  std::uint32_t add_node(Vec3 p);
  std::uint32_t add_face(std::array<std::uint32_t, 3> v, std::int32_t in, std::int32_t out,
                         std::uint32_t parent);
  void kill(std::uint32_t f);
  void set_outer(std::uint32_t f, std::int32_t out);
  void add_grain(std::uint32_t node, std::int32_t g);
  bool on_grain(std::uint32_t node, std::int32_t g) const {
    return std::binary_search(node_grains_[node].begin(), node_grains_[node].end(), g);
  }
  std::vector<std::uint32_t> edge_faces(std::uint32_t a, std::uint32_t b) const;
  std::vector<std::uint32_t> node_faces(std::uint32_t n) const;
  bool grain_has_edge(std::uint32_t a, std::uint32_t b, std::int32_t g) const;
  std::vector<std::int32_t> face_grains(const Face& f) const {
    if (f.out == kPoreRegion) return {f.in};
    return {std::min(f.in, f.out), std::max(f.in, f.out)};
  }
  std::vector<std::int32_t> edge_grains(std::uint32_t a, std::uint32_t b) const;
  static bool face_of(const Face& f, std::int32_t g) { return f.in == g || f.out == g; }
  // The face's nodes as seen from outside grain g.
  static std::array<std::uint32_t, 3> oriented(const Face& f, std::int32_t g) {
    return f.in == g ? f.v : std::array<std::uint32_t, 3>{f.v[0], f.v[2], f.v[1]};
  }
  bool shares_grain(std::uint32_t node, const std::vector<std::int32_t>& grains) const;
  Tri tri(std::uint32_t f) const {
    const auto& v = faces_[f].v;
    return {v, {pos_[v[0]], pos_[v[1]], pos_[v[2]]}};
  }
  static Vec3 tri_lo(const Tri& t) {
    return {std::min({t.p[0].x, t.p[1].x, t.p[2].x}), std::min({t.p[0].y, t.p[1].y, t.p[2].y}),
            std::min({t.p[0].z, t.p[1].z, t.p[2].z})};
  }
  static Vec3 tri_hi(const Tri& t) {
    return {std::max({t.p[0].x, t.p[1].x, t.p[2].x}), std::max({t.p[0].y, t.p[1].y, t.p[2].y}),
            std::max({t.p[0].z, t.p[1].z, t.p[2].z})};
  }
  Vec3 centroid(std::uint32_t f) const {
    const auto& v = faces_[f].v;
    return (1.0 / 3.0) * (pos_[v[0]] + pos_[v[1]] + pos_[v[2]]);
  }

  // --- operations (inside a transaction) ---
  void move_node(std::uint32_t n, Vec3 p);
  void split_face(std::uint32_t f, std::uint32_t p);
  void split_edge(std::uint32_t a, std::uint32_t b, std::uint32_t p);
  void replace_node(std::uint32_t drop, std::uint32_t keep);

  // --- transactions ---
  void begin();
  // Keeps the change if it is valid, else undoes it; returns which. Conflicts between faces of
  // grains a and b (the pair being cleaned up) count even where the faces they replaced had them.
  bool commit(std::int32_t a, std::int32_t b);
  bool transaction_valid(std::int32_t a, std::int32_t b) const;
  bool pair_clean(std::int32_t a, std::int32_t b) const;
  void rollback();

  // Closest point of grain g's surface to p, ignoring faces that contain node `skip`.
  struct SurfacePoint {
    double dist = std::numeric_limits<double>::infinity();
    std::uint32_t face = 0;
    Vec3 point;
  };
  SurfacePoint closest_on_grain(Vec3 p, std::int32_t g, std::uint32_t skip) const;

  // --- contacts ---
  enum class Placement { onto, stay, halfway, touching_only };
  std::vector<std::pair<std::int32_t, std::int32_t>> contact_pairs() const;
  std::vector<std::uint32_t> grain_nodes(std::int32_t g) const;
  struct Joined {
    bool touching = false;  // some feature closer than eps
    bool complete = true;   // every patch shared (else an overlap could hide between the grains)
  };
  Joined join_pair(std::int32_t a, std::int32_t b, Placement placement);
  void snap_node(std::uint32_t v, std::int32_t g, Placement placement);
  bool share_patch(std::int32_t a, std::int32_t b);
  bool separate_pair(std::int32_t a, std::int32_t b, double step);
  bool has_face_of(std::uint32_t n, std::int32_t g) const;
  bool trace_edge(std::uint32_t u, std::uint32_t w, std::int32_t a, std::int32_t b,
                  std::vector<std::vector<std::uint32_t>>& chains);
  bool fill_patch(const std::vector<std::vector<std::uint32_t>>& rim, double patch_area,
                  std::int32_t a, std::int32_t b);

  template <class Fn>
  void visit_faces(Vec3 lo, Vec3 hi, Fn&& fn) const {
    ++stamp_now_;
    stamp_.resize(faces_.size(), 0);
    grid_.visit(lo, hi, [&](std::uint32_t f) {
      if (stamp_[f] == stamp_now_ || !faces_[f].alive) return;
      stamp_[f] = stamp_now_;
      fn(f);
    });
  }
  std::uint32_t resolve(std::uint32_t n) const {
    while (forward_[n] != n) n = forward_[n];
    return n;
  }

  double r_;          // merge radius
  double tau_;        // features closer than this to a node are that node (no slivers)
  double min_sep_;    // no new node closer than this to another one
  double eps_;        // closer than this counts as touching
  double angle_eps_;  // flatter than this counts as touching
  std::vector<Vec3> pos_;
  std::vector<Face> faces_;
  std::vector<std::uint32_t> parent_;                   // per face: the face it replaced
  std::vector<std::vector<std::uint32_t>> node_faces_;  // may list dead faces
  std::vector<std::vector<std::int32_t>> node_grains_;  // sorted
  std::vector<std::vector<std::uint32_t>> grain_faces_;  // may list dead faces and old ones
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> edge_faces_;  // may list dead
  std::vector<std::uint32_t> forward_;     // node merged into another (itself otherwise)
  std::vector<std::uint32_t> input_node_;  // node of each input vertex (before forwarding)
  FaceGrid grid_;
  mutable std::vector<std::uint32_t> stamp_;  // per face, to visit each face once per query
  mutable std::uint32_t stamp_now_ = 0;
  std::size_t unresolved_ = 0;
  std::size_t separated_ = 0;
  std::vector<Vec3> cg_;         // per grain, from the pack
  std::vector<double> volume_;   // per grain, from the pack

  struct Transaction {
    bool open = false;
    std::uint32_t first_face = 0;  // faces from here on were added in it
    std::vector<std::uint32_t> killed;
    std::vector<std::pair<std::uint32_t, Vec3>> moved;  // node, position before
    std::vector<std::pair<std::uint32_t, std::int32_t>> grains_added;
    std::vector<std::pair<std::uint32_t, std::int32_t>> outer_set;  // face, outer before
    std::vector<std::uint32_t> forwarded;
  } txn_;
};

double mean_edge_length(const Pack& pack) {
  double sum = 0.0;
  std::size_t count = 0;
  for (std::size_t g = 0; g < pack.grains.size(); ++g)
    for (const auto& t : pack.triangles)
      for (int k = 0; k < 3; ++k) {
        const auto a = pack.vertex(g, t[k]), b = pack.vertex(g, t[(k + 1) % 3]);
        sum += std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                         (a[2] - b[2]) * (a[2] - b[2]));
        ++count;
      }
  return count ? sum / static_cast<double>(count) : 1.0;
}

// Merges the pack's vertices of different grains closer than the radius (identical ones first):
// pairs in order of distance (ties by index, so the result depends on the pack only), joined by
// union-find unless the two clusters share a grain (a grain's own vertices never merge: that
// would collapse its edges). A cluster's node is at its members' mean.
Complex::Complex(const Pack& pack, double radius)
    : r_(radius),
      tau_(0.5 * radius),
      min_sep_(0.05 * tau_),
      eps_(1e-6 * radius),
      angle_eps_(1e-6),
      grid_(std::max(mean_edge_length(pack), 4.0 * radius), 4.0 * radius) {
  const std::size_t n_grains = pack.grains.size();
  const std::uint32_t per = pack.vertices_per_grain;
  const std::size_t n_in = n_grains * per;
  auto at = [&](std::size_t i) {
    return Vec3{pack.vertices[3 * i], pack.vertices[3 * i + 1], pack.vertices[3 * i + 2]};
  };

  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> cells;
  const double inv = 1.0 / radius;
  auto cell_of = [&](double x) { return static_cast<std::int64_t>(std::floor(x * inv)); };
  for (std::size_t i = 0; i < n_in; ++i) {
    const Vec3 p = at(i);
    cells[cell_key(cell_of(p.x), cell_of(p.y), cell_of(p.z))].push_back(static_cast<std::uint32_t>(i));
  }
  std::vector<std::tuple<double, std::uint32_t, std::uint32_t>> pairs;
  for (std::size_t i = 0; i < n_in; ++i) {
    const Vec3 p = at(i);
    const std::int64_t cx = cell_of(p.x), cy = cell_of(p.y), cz = cell_of(p.z);
    for (std::int64_t x = cx - 1; x <= cx + 1; ++x)
      for (std::int64_t y = cy - 1; y <= cy + 1; ++y)
        for (std::int64_t z = cz - 1; z <= cz + 1; ++z) {
          const auto it = cells.find(cell_key(x, y, z));
          if (it == cells.end()) continue;
          for (std::uint32_t j : it->second) {
            if (j <= i || j / per == i / per) continue;
            const double d = norm(at(j) - p);
            if (d < radius) pairs.emplace_back(d, static_cast<std::uint32_t>(i), j);
          }
        }
  }
  std::sort(pairs.begin(), pairs.end());

  std::vector<std::uint32_t> parent(n_in);
  std::vector<std::vector<std::uint32_t>> cluster_grains(n_in);
  for (std::size_t i = 0; i < n_in; ++i) {
    parent[i] = static_cast<std::uint32_t>(i);
    cluster_grains[i] = {static_cast<std::uint32_t>(i / per)};
  }
  auto find = [&](std::uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const auto& [d, i, j] : pairs) {
    std::uint32_t a = find(i), b = find(j);
    if (a == b) continue;
    const auto& ga = cluster_grains[a];
    const auto& gb = cluster_grains[b];
    bool overlap = false;
    for (std::uint32_t g : ga)
      if (std::binary_search(gb.begin(), gb.end(), g)) overlap = true;
    if (overlap) continue;
    if (b < a) std::swap(a, b);
    parent[b] = a;
    std::vector<std::uint32_t> merged;
    std::merge(ga.begin(), ga.end(), gb.begin(), gb.end(), std::back_inserter(merged));
    cluster_grains[a] = std::move(merged);
    cluster_grains[b].clear();
  }

  // Nodes in order of their first member; positions are member means in index order.
  std::vector<std::uint32_t> node_of_root(n_in, kNone);
  std::vector<Vec3> sum;
  std::vector<std::uint32_t> count;
  input_node_.resize(n_in);
  for (std::size_t i = 0; i < n_in; ++i) {
    const std::uint32_t root = find(static_cast<std::uint32_t>(i));
    if (node_of_root[root] == kNone) {
      node_of_root[root] = static_cast<std::uint32_t>(sum.size());
      sum.push_back({});
      count.push_back(0);
    }
    const std::uint32_t node = node_of_root[root];
    input_node_[i] = node;
    sum[node] += at(i);
    ++count[node];
  }
  for (std::size_t n = 0; n < sum.size(); ++n)
    add_node(count[n] == 1 ? sum[n] : (1.0 / count[n]) * sum[n]);

  grain_faces_.resize(n_grains);
  for (const PackGrain& g : pack.grains) {
    cg_.push_back({g.cg[0], g.cg[1], g.cg[2]});
    volume_.push_back(g.volume);
  }
  faces_.reserve(n_grains * pack.triangles.size() * 2);
  for (std::size_t g = 0; g < n_grains; ++g)
    for (const auto& t : pack.triangles)
      add_face({input_node_[g * per + t[0]], input_node_[g * per + t[1]], input_node_[g * per + t[2]]},
               static_cast<std::int32_t>(g), kPoreRegion, kNone);
}

// ---------------------------------------------------------------------------------------------
// Bookkeeping

std::uint32_t Complex::add_node(Vec3 p) {
  pos_.push_back(p);
  node_faces_.emplace_back();
  node_grains_.emplace_back();
  forward_.push_back(static_cast<std::uint32_t>(forward_.size()));
  return static_cast<std::uint32_t>(pos_.size() - 1);
}

void Complex::add_grain(std::uint32_t node, std::int32_t g) {
  auto& list = node_grains_[node];
  const auto it = std::lower_bound(list.begin(), list.end(), g);
  if (it != list.end() && *it == g) return;
  list.insert(it, g);
  if (txn_.open) txn_.grains_added.emplace_back(node, g);
}

std::uint32_t Complex::add_face(std::array<std::uint32_t, 3> v, std::int32_t in, std::int32_t out,
                                std::uint32_t parent) {
  const auto id = static_cast<std::uint32_t>(faces_.size());
  faces_.push_back({v, in, out, true});
  parent_.push_back(parent);
  Vec3 lo = pos_[v[0]], hi = pos_[v[0]];
  for (int k = 0; k < 3; ++k) {
    node_faces_[v[k]].push_back(id);
    add_grain(v[k], in);
    if (out != kPoreRegion) add_grain(v[k], out);
    edge_faces_[edge_key(v[k], v[(k + 1) % 3])].push_back(id);
    const Vec3 p = pos_[v[k]];
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  grid_.insert(id, lo, hi);
  grain_faces_[static_cast<std::size_t>(in)].push_back(id);
  if (out != kPoreRegion) grain_faces_[static_cast<std::size_t>(out)].push_back(id);
  return id;
}

void Complex::kill(std::uint32_t f) {
  faces_[f].alive = false;
  if (txn_.open) txn_.killed.push_back(f);
}

void Complex::set_outer(std::uint32_t f, std::int32_t out) {
  if (txn_.open) txn_.outer_set.emplace_back(f, faces_[f].out);
  faces_[f].out = out;
  grain_faces_[static_cast<std::size_t>(out)].push_back(f);
  for (std::uint32_t n : faces_[f].v) add_grain(n, out);
}

std::vector<std::uint32_t> Complex::edge_faces(std::uint32_t a, std::uint32_t b) const {
  std::vector<std::uint32_t> out;
  const auto it = edge_faces_.find(edge_key(a, b));
  if (it == edge_faces_.end()) return out;
  for (std::uint32_t f : it->second)
    if (faces_[f].alive) out.push_back(f);
  return out;
}

std::vector<std::uint32_t> Complex::node_faces(std::uint32_t n) const {
  std::vector<std::uint32_t> out;
  for (std::uint32_t f : node_faces_[n])
    if (faces_[f].alive) out.push_back(f);
  return out;
}

bool Complex::grain_has_edge(std::uint32_t a, std::uint32_t b, std::int32_t g) const {
  for (std::uint32_t f : edge_faces(a, b))
    if (face_of(faces_[f], g)) return true;
  return false;
}

std::vector<std::int32_t> Complex::edge_grains(std::uint32_t a, std::uint32_t b) const {
  std::vector<std::int32_t> out;
  for (std::uint32_t f : edge_faces(a, b)) {
    out.push_back(faces_[f].in);
    if (faces_[f].out != kPoreRegion) out.push_back(faces_[f].out);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

bool Complex::shares_grain(std::uint32_t node, const std::vector<std::int32_t>& grains) const {
  for (std::int32_t g : grains)
    if (on_grain(node, g)) return true;
  return false;
}

// ---------------------------------------------------------------------------------------------
// Operations

// Moving a node re-creates its faces, so that every face whose shape changes is a new face of
// the transaction (with the old one as its parent) and the grid knows its new box.
void Complex::move_node(std::uint32_t n, Vec3 p) {
  if (txn_.open) txn_.moved.emplace_back(n, pos_[n]);
  pos_[n] = p;
  for (std::uint32_t f : node_faces(n)) {
    const Face old = faces_[f];
    kill(f);
    add_face(old.v, old.in, old.out, f);
  }
}

void Complex::split_face(std::uint32_t f, std::uint32_t p) {
  const Face old = faces_[f];
  kill(f);
  for (int k = 0; k < 3; ++k) add_face({old.v[k], old.v[(k + 1) % 3], p}, old.in, old.out, f);
}

void Complex::split_edge(std::uint32_t a, std::uint32_t b, std::uint32_t p) {
  for (std::uint32_t f : edge_faces(a, b)) {
    const Face old = faces_[f];
    int k = 0;
    while (!((old.v[k] == a && old.v[(k + 1) % 3] == b) || (old.v[k] == b && old.v[(k + 1) % 3] == a))) ++k;
    const std::uint32_t s = old.v[k], e = old.v[(k + 1) % 3], o = old.v[(k + 2) % 3];
    kill(f);
    add_face({s, p, o}, old.in, old.out, f);
    add_face({p, e, o}, old.in, old.out, f);
  }
}

void Complex::replace_node(std::uint32_t drop, std::uint32_t keep) {
  for (std::uint32_t f : node_faces(drop)) {
    Face old = faces_[f];
    kill(f);
    for (auto& n : old.v)
      if (n == drop) n = keep;
    add_face(old.v, old.in, old.out, f);
  }
  forward_[drop] = keep;
  if (txn_.open) txn_.forwarded.push_back(drop);
}

// ---------------------------------------------------------------------------------------------
// Transactions

void Complex::begin() {
  txn_ = Transaction{};
  txn_.open = true;
  txn_.first_face = static_cast<std::uint32_t>(faces_.size());
}

bool Complex::commit(std::int32_t a, std::int32_t b) {
  const bool valid = transaction_valid(a, b);
  if (!valid) rollback();
  txn_ = Transaction{};
  return valid;
}

// Every new face against the faces near it that are not new, and against the other new faces.
// A conflict between faces of one grain (a fold) or of the pair being cleaned up always counts;
// one between other grains only if the faces they replaced (as they were before the transaction)
// did not have it already (grains that touched slightly overlapping stay so until their own
// contact is cleaned up). Then no face of a may meet one of b improperly anywhere.
bool Complex::transaction_valid(std::int32_t a, std::int32_t b) const {
  std::unordered_map<std::uint32_t, Vec3> before;
  for (auto it = txn_.moved.rbegin(); it != txn_.moved.rend(); ++it) before[it->first] = it->second;
  auto old_tri = [&](std::uint32_t f) {
    Tri t = tri(f);
    for (int k = 0; k < 3; ++k) {
      const auto it = before.find(t.id[k]);
      if (it != before.end()) t.p[k] = it->second;
    }
    return t;
  };
  // The face before the transaction that a new face descends from (kNone: none).
  auto origin = [&](std::uint32_t f) {
    while (f != kNone && f >= txn_.first_face) f = parent_[f];
    return f;
  };
  std::vector<std::uint32_t> fresh;
  for (std::uint32_t f = txn_.first_face; f < faces_.size(); ++f)
    if (faces_[f].alive) fresh.push_back(f);

  const Vec3 pad{eps_, eps_, eps_};
  for (std::size_t i = 0; i < fresh.size(); ++i) {
    const std::uint32_t f = fresh[i];
    const Tri tf = tri(f);
    const std::uint32_t of = origin(f);
    const std::vector<std::int32_t> gf = face_grains(faces_[f]);
    auto same_grain = [&](const Face& x) {
      for (std::int32_t g : gf)
        if (face_of(x, g)) return true;
      return false;
    };
    Vec3 lo = tf.p[0], hi = tf.p[0];
    for (const Vec3& p : tf.p) {
      lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
      hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
    }
    bool bad = false;
    visit_faces(lo - pad, hi + pad, [&](std::uint32_t x) {
      if (bad) return;
      if (x >= txn_.first_face && x <= f) return;  // pairs of new faces: once
      const Face& fx = faces_[x];
      const Tri tx = tri(x);
      // Within one grain's surface nothing is excused, not even one face twice.
      const bool same = same_grain(fx);
      if (same) {
        auto s1 = tf.id, s2 = tx.id;
        std::sort(s1.begin(), s1.end());
        std::sort(s2.begin(), s2.end());
        if (s1 == s2) {
          bad = true;
          return;
        }
      }
      if (!conflict(tf, tx, eps_, angle_eps_)) return;
      const bool the_pair =
          (face_of(faces_[f], a) && face_of(fx, b)) || (face_of(faces_[f], b) && face_of(fx, a));
      const std::uint32_t ox = x >= txn_.first_face ? origin(x) : x;
      if (!same && !the_pair && of != kNone && ox != kNone && of != ox &&
          conflict(old_tri(of), old_tri(ox), eps_, angle_eps_))
        return;
      bad = true;
    });
    if (bad) return false;
  }
  // And the pair itself must be clean now, also where no face was changed.
  return pair_clean(a, b);
}

// No face of a meets one of b other than in shared nodes and edges.
bool Complex::pair_clean(std::int32_t a, std::int32_t b) const {
  const Vec3 pad{eps_, eps_, eps_};
  for (std::uint32_t f : grain_faces_[static_cast<std::size_t>(a)]) {
    if (!faces_[f].alive || !face_of(faces_[f], a) || face_of(faces_[f], b)) continue;
    const Tri tf = tri(f);
    bool bad = false;
    visit_faces(tri_lo(tf) - pad, tri_hi(tf) + pad, [&](std::uint32_t x) {
      if (bad || !face_of(faces_[x], b) || face_of(faces_[x], a)) return;
      bad = conflict(tf, tri(x), eps_, angle_eps_);
    });
    if (bad) return false;
  }
  return true;
}

void Complex::rollback() {
  if (!txn_.open) return;  // nothing begun (or already committed or rolled back)
  for (std::uint32_t f = txn_.first_face; f < faces_.size(); ++f) faces_[f].alive = false;
  for (std::uint32_t f : txn_.killed)
    if (f < txn_.first_face) faces_[f].alive = true;
  for (auto it = txn_.moved.rbegin(); it != txn_.moved.rend(); ++it) pos_[it->first] = it->second;
  for (auto it = txn_.outer_set.rbegin(); it != txn_.outer_set.rend(); ++it)
    faces_[it->first].out = it->second;
  for (const auto& [node, g] : txn_.grains_added) {
    auto& list = node_grains_[node];
    list.erase(std::remove(list.begin(), list.end(), g), list.end());
  }
  for (std::uint32_t n : txn_.forwarded) forward_[n] = n;
  txn_ = Transaction{};
}

Complex::SurfacePoint Complex::closest_on_grain(Vec3 p, std::int32_t g, std::uint32_t skip) const {
  SurfacePoint best;
  const Vec3 pad{2.0 * r_, 2.0 * r_, 2.0 * r_};
  visit_faces(p - pad, p + pad, [&](std::uint32_t f) {
    const Face& face = faces_[f];
    if (!face_of(face, g)) return;
    if (face.v[0] == skip || face.v[1] == skip || face.v[2] == skip) return;
    const Vec3 q = closest_on_triangle(p, pos_[face.v[0]], pos_[face.v[1]], pos_[face.v[2]]);
    const double d = norm(q - p);
    if (d < best.dist || (d == best.dist && f < best.face)) best = {d, f, q};
  });
  return best;
}

// ---------------------------------------------------------------------------------------------
// The passes

// Which pairs of grains have faces within the radius of each other: those are cleaned up.
std::vector<std::pair<std::int32_t, std::int32_t>> Complex::contact_pairs() const {
  std::set<std::pair<std::int32_t, std::int32_t>> pairs;
  for (std::uint32_t f = 0; f < faces_.size(); ++f) {
    if (!faces_[f].alive) continue;
    const Tri tf = tri(f);
    const Vec3 lo = tri_lo(tf) - Vec3{r_, r_, r_}, hi = tri_hi(tf) + Vec3{r_, r_, r_};
    const std::vector<std::int32_t> gf = face_grains(faces_[f]);
    visit_faces(lo, hi, [&](std::uint32_t x) {
      if (x <= f) return;
      const Tri tx = tri(x);
      const Vec3 xl = tri_lo(tx), xh = tri_hi(tx);
      if (xl.x > hi.x || xl.y > hi.y || xl.z > hi.z || xh.x < lo.x || xh.y < lo.y || xh.z < lo.z) return;
      std::vector<std::pair<std::int32_t, std::int32_t>> new_pairs;
      for (std::int32_t g : gf)
        for (std::int32_t h : face_grains(faces_[x]))
          if (g != h && !pairs.count(std::minmax(g, h))) new_pairs.push_back(std::minmax(g, h));
      if (new_pairs.empty()) return;
      double d = std::numeric_limits<double>::infinity();
      for (int k = 0; k < 3 && d >= r_; ++k) {
        d = std::min(d, segment_triangle_distance(tf.p[k], tf.p[(k + 1) % 3], tx.p[0], tx.p[1], tx.p[2]));
        d = std::min(d, segment_triangle_distance(tx.p[k], tx.p[(k + 1) % 3], tf.p[0], tf.p[1], tf.p[2]));
      }
      if (d < r_) pairs.insert(new_pairs.begin(), new_pairs.end());
    });
  }
  return {pairs.begin(), pairs.end()};
}

std::vector<std::uint32_t> Complex::grain_nodes(std::int32_t g) const {
  std::vector<std::uint32_t> out;
  for (std::uint32_t f : grain_faces_[static_cast<std::size_t>(g)])
    if (faces_[f].alive && face_of(faces_[f], g)) out.insert(out.end(), faces_[f].v.begin(), faces_[f].v.end());
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// Each pair of grains in contact is cleaned up in one transaction, which is kept only if no face
// of the one then meets a face of the other improperly (and no other pair is made worse). Where
// a node goes when it joins the other grain's surface is tried in this order: onto that surface
// (it keeps its plane; the node's own grain bends by less than the radius), staying where it is
// (the surface bends), halfway; last, only the touching features are joined and near ones are
// left as narrow gaps. A pair that touches and cannot be cleaned up is counted unresolved.
void Complex::clean_up_contacts() {
  for (const auto& [a, b] : contact_pairs()) {
    bool touching = false, done = false;
    for (const Placement placement :
         {Placement::onto, Placement::stay, Placement::halfway, Placement::touching_only}) {
      begin();
      const Joined joined = join_pair(a, b, placement);
      touching = touching || joined.touching;
      if (!joined.complete) {
        rollback();
        continue;
      }
      if ((done = commit(a, b))) break;
    }
    // Near but not touching, and no join held: a narrow gap stays, unless the pair's faces meet
    // anyway (an edge of one through a face of the other, or nodes moved by earlier joins).
    if (done || (!touching && pair_clean(a, b))) continue;
    // Separate: a gap of a quarter radius, then wider ones should that still leave the faces
    // meeting (a crossing deeper than the first step) or fold the smaller grain.
    bool separated = false;
    for (const double step : {0.25, 0.5, 1.0}) {
      begin();
      if (!separate_pair(a, b, step)) {
        rollback();
        break;
      }
      if ((separated = commit(a, b))) break;  // a failed commit has rolled the step back
    }
    if (separated) {
      ++separated_;
    } else {
      ++unresolved_;
    }
  }
}

// The last resort for a pair that touches but cannot be joined (intricate flat contacts): the
// smaller grain gives way, its nodes near the other grain (not those it shares with any grain)
// moving towards its centre by `step` x the radius. That leaves a narrow gap where they touched:
// no contact there, and the grain a little smaller.
bool Complex::separate_pair(std::int32_t a, std::int32_t b, double step) {
  const bool a_smaller = volume_[static_cast<std::size_t>(a)] <= volume_[static_cast<std::size_t>(b)];
  const std::int32_t g = a_smaller ? a : b, o = a_smaller ? b : a;
  const Vec3 centre = cg_[static_cast<std::size_t>(g)];
  std::vector<std::uint32_t> nodes;
  for (std::uint32_t f : grain_faces_[static_cast<std::size_t>(g)]) {
    if (!faces_[f].alive || !face_of(faces_[f], g)) continue;
    const Tri tf = tri(f);
    const Vec3 pad{2.0 * r_, 2.0 * r_, 2.0 * r_};
    bool near = false;
    visit_faces(tri_lo(tf) - pad, tri_hi(tf) + pad, [&](std::uint32_t x) {
      if (near || !face_of(faces_[x], o)) return;
      const Tri tx = tri(x);
      for (int k = 0; k < 3 && !near; ++k)
        near = segment_triangle_distance(tf.p[k], tf.p[(k + 1) % 3], tx.p[0], tx.p[1], tx.p[2]) < 2.0 * r_ ||
               segment_triangle_distance(tx.p[k], tx.p[(k + 1) % 3], tf.p[0], tf.p[1], tf.p[2]) < 2.0 * r_;
    });
    if (near)
      for (std::uint32_t n : tf.id)
        if (node_grains_[n].size() == 1) nodes.push_back(n);
  }
  std::sort(nodes.begin(), nodes.end());
  nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
  for (std::uint32_t n : nodes) move_node(n, pos_[n] + (step * r_) * kern::normalized(centre - pos_[n]));
  return !nodes.empty();
}

// Joins grains a and b where they are within the radius of each other.
//  - A node of one within the radius of the other's surface becomes a node of that surface where
//    it is closest: of the face (split in three) or, near an edge, of the edge (split in two, on
//    all of its faces); near one of the surface's nodes it merges with that node, so that no
//    sliver faces appear.
//  - Two edges that pass within the radius of each other away from their ends (near an end, that
//    end is a node near an edge: above) are split at one new node between their closest points.
//    An edge lying across a face crosses two of its edges, so a pair whose edge was split
//    meanwhile goes on with the part of it nearest the other edge.
//  - Where one grain then lies on the other over more than a point, they share faces there
//    (share_patch). If that fails anywhere, the join is incomplete: the grains' faces there
//    would lie on each other without crossing, hiding a sliver that both would enclose.
// Closest first; ties by node and edge ids, so the result depends on the pack only.
Complex::Joined Complex::join_pair(std::int32_t a, std::int32_t b, Placement placement) {
  Joined joined;
  // Both edges away from their ends by tau: the crossing is not a sliver of either.
  auto clear_of_ends = [&](const SegmentPair& sp, double len1, double len2) {
    return sp.s * len1 > tau_ && (1.0 - sp.s) * len1 > tau_ && sp.t * len2 > tau_ &&
           (1.0 - sp.t) * len2 > tau_;
  };
  auto ends = [](std::uint64_t e) {
    return std::pair{static_cast<std::uint32_t>(e >> 32), static_cast<std::uint32_t>(e)};
  };
  // An edge of grain g and not of grain h.
  auto edge_of = [&](std::uint64_t e, std::int32_t g, std::int32_t h) {
    const auto [u, w] = ends(e);
    const std::vector<std::int32_t> eg = edge_grains(u, w);
    return std::binary_search(eg.begin(), eg.end(), g) && !std::binary_search(eg.begin(), eg.end(), h);
  };
  // Pairs of edges (of a, of b) within the radius, with their closest points.
  auto near_edge_pairs = [&]() {
    // Only edges of a within the radius of b's box.
    Vec3 b_lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
              std::numeric_limits<double>::infinity()};
    Vec3 b_hi = -1.0 * b_lo;
    for (std::uint32_t n : grain_nodes(b)) {
      const Vec3 p = pos_[n];
      b_lo = {std::min(b_lo.x, p.x), std::min(b_lo.y, p.y), std::min(b_lo.z, p.z)};
      b_hi = {std::max(b_hi.x, p.x), std::max(b_hi.y, p.y), std::max(b_hi.z, p.z)};
    }
    b_lo = b_lo - Vec3{r_, r_, r_};
    b_hi = b_hi + Vec3{r_, r_, r_};
    auto outside = [](Vec3 lo, Vec3 hi, Vec3 box_lo, Vec3 box_hi) {
      return lo.x > box_hi.x || lo.y > box_hi.y || lo.z > box_hi.z || hi.x < box_lo.x ||
             hi.y < box_lo.y || hi.z < box_lo.z;
    };
    std::vector<std::uint64_t> edges_a;
    for (std::uint32_t f : grain_faces_[static_cast<std::size_t>(a)])
      if (faces_[f].alive && face_of(faces_[f], a) && !outside(tri_lo(tri(f)), tri_hi(tri(f)), b_lo, b_hi))
        for (int k = 0; k < 3; ++k) edges_a.push_back(edge_key(faces_[f].v[k], faces_[f].v[(k + 1) % 3]));
    std::sort(edges_a.begin(), edges_a.end());
    edges_a.erase(std::unique(edges_a.begin(), edges_a.end()), edges_a.end());
    std::vector<std::tuple<double, std::uint64_t, std::uint64_t>> out;
    for (const std::uint64_t e : edges_a) {
      if (!edge_of(e, a, b)) continue;
      const auto [u, w] = ends(e);
      const Vec3 pu = pos_[u], pw = pos_[w];
      const Vec3 lo{std::min(pu.x, pw.x) - r_, std::min(pu.y, pw.y) - r_, std::min(pu.z, pw.z) - r_};
      const Vec3 hi{std::max(pu.x, pw.x) + r_, std::max(pu.y, pw.y) + r_, std::max(pu.z, pw.z) + r_};
      visit_faces(lo, hi, [&](std::uint32_t f) {
        if (!face_of(faces_[f], b)) return;
        const Tri tf = tri(f);
        if (outside(tri_lo(tf), tri_hi(tf), lo, hi)) return;
        for (int k = 0; k < 3; ++k) {
          const std::uint32_t c = faces_[f].v[k], d = faces_[f].v[(k + 1) % 3];
          if (c == u || c == w || d == u || d == w) continue;
          const SegmentPair sp = closest_segments(pu, pw, pos_[c], pos_[d]);
          const double dist = norm(sp.on_first - sp.on_second);
          if (dist < r_ && edge_of(edge_key(c, d), b, a)) out.emplace_back(dist, e, edge_key(c, d));
        }
      });
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  };

  // Touching edges next to an end: that end has to join the other grain even when only touching
  // features are joined.
  std::unordered_set<std::uint32_t> needed;
  for (const auto& [dist, e1, e2] : near_edge_pairs()) {
    if (dist >= eps_) break;
    joined.touching = true;
    const auto [p1, q1] = ends(e1);
    const auto [p2, q2] = ends(e2);
    const SegmentPair sp = closest_segments(pos_[p1], pos_[q1], pos_[p2], pos_[q2]);
    for (const auto& [n, t, len] : {std::tuple{p1, sp.s, norm(pos_[q1] - pos_[p1])}, std::tuple{q1, 1.0 - sp.s, norm(pos_[q1] - pos_[p1])},
                                    std::tuple{p2, sp.t, norm(pos_[q2] - pos_[p2])}, std::tuple{q2, 1.0 - sp.t, norm(pos_[q2] - pos_[p2])}})
      if (t * len <= tau_) needed.insert(n);
  }

  std::vector<std::tuple<double, std::uint32_t, std::int32_t>> near_nodes;
  for (const auto& [g, h] : {std::pair{a, b}, std::pair{b, a}})
    for (std::uint32_t n : grain_nodes(g)) {
      if (on_grain(n, h)) continue;
      const SurfacePoint sp = closest_on_grain(pos_[n], h, n);
      if (sp.dist < r_) near_nodes.emplace_back(sp.dist, n, h);
    }
  std::sort(near_nodes.begin(), near_nodes.end());
  for (const auto& [d0, n0, h] : near_nodes) {
    joined.touching = joined.touching || d0 < eps_;
    if (placement == Placement::touching_only && d0 >= eps_ && !needed.count(n0)) continue;
    snap_node(resolve(n0), h, placement);
  }

  const auto near_edges = near_edge_pairs();
  std::unordered_map<std::uint64_t, std::pair<std::uint64_t, std::uint64_t>> parts;
  auto distance = [&](std::uint64_t e1, std::uint64_t e2) {
    const auto [p1, q1] = ends(e1);
    const auto [p2, q2] = ends(e2);
    const SegmentPair sp = closest_segments(pos_[p1], pos_[q1], pos_[p2], pos_[q2]);
    return norm(sp.on_first - sp.on_second);
  };
  auto current = [&](std::uint64_t e, std::uint64_t other) {
    for (auto it = parts.find(e); it != parts.end(); it = parts.find(e))
      e = distance(it->second.first, other) <= distance(it->second.second, other) ? it->second.first
                                                                                  : it->second.second;
    return e;
  };
  for (const auto& [dist0, e1_0, e2_0] : near_edges) {
    if (placement == Placement::touching_only && dist0 >= eps_) continue;
    const std::uint64_t e1 = current(e1_0, e2_0);
    const std::uint64_t e2 = current(e2_0, e1);
    const auto [p1, q1] = ends(e1);
    const auto [p2, q2] = ends(e2);
    if (p1 == p2 || p1 == q2 || q1 == p2 || q1 == q2) continue;
    if (!edge_of(e1, a, b) || !edge_of(e2, b, a)) continue;
    const SegmentPair sp = closest_segments(pos_[p1], pos_[q1], pos_[p2], pos_[q2]);
    if (norm(sp.on_first - sp.on_second) >= r_ ||
        !clear_of_ends(sp, norm(pos_[q1] - pos_[p1]), norm(pos_[q2] - pos_[p2])))
      continue;
    const Vec3 target = placement == Placement::onto || placement == Placement::touching_only ? sp.on_second
                        : placement == Placement::stay ? sp.on_first
                                                       : 0.5 * (sp.on_first + sp.on_second);
    const std::uint32_t x = add_node(target);
    split_edge(p1, q1, x);
    split_edge(p2, q2, x);
    parts[e1] = {edge_key(p1, x), edge_key(x, q1)};
    parts[e2] = {edge_key(p2, x), edge_key(x, q2)};
  }

  joined.complete = share_patch(a, b) && share_patch(b, a);
  return joined;
}

// Node v (of some grain) joins the surface of grain g where it is closest (join_pair).
void Complex::snap_node(std::uint32_t v, std::int32_t g, Placement placement) {
  if (on_grain(v, g)) return;
  const SurfacePoint sp = closest_on_grain(pos_[v], g, v);
  if (sp.dist >= r_) return;
  const Face face = faces_[sp.face];
  const Vec3 q = sp.point, here = pos_[v];
  auto place = [&](Vec3 onto) {
    switch (placement) {
      case Placement::stay: return here;
      case Placement::halfway: return 0.5 * (onto + here);
      default: return onto;
    }
  };
  int corner = 0;
  for (int k = 1; k < 3; ++k)
    if (norm(pos_[face.v[k]] - q) < norm(pos_[face.v[corner]] - q)) corner = k;
  if (norm(pos_[face.v[corner]] - q) < tau_) {
    const std::uint32_t w = face.v[corner];
    if (shares_grain(w, node_grains_[v])) return;
    const Vec3 target = place(pos_[w]);
    if (target.x != pos_[w].x || target.y != pos_[w].y || target.z != pos_[w].z) move_node(w, target);
    replace_node(v, w);
    return;
  }
  for (int k = 0; k < 3; ++k) {
    const std::uint32_t e0 = face.v[k], e1 = face.v[(k + 1) % 3];
    const Vec3 e = closest_on_segment(q, pos_[e0], pos_[e1]);
    if (norm(e - q) >= tau_) continue;
    if (norm(e - pos_[e0]) < tau_ || norm(e - pos_[e1]) < tau_) return;
    if (shares_grain(v, edge_grains(e0, e1))) return;
    move_node(v, place(e));
    split_edge(e0, e1, v);
    return;
  }
  if (shares_grain(v, face_grains(face))) return;
  move_node(v, place(q));
  split_face(sp.face, v);
}

// Where grain A lies on grain B over more than a point (an edge of A on a face of B, a face of A
// on faces of B: flat mica and feldspar faces, or nodes that join_pair put on B), the faces of A
// whose nodes are all on B (the patch) are replaced by the faces of B under them, which both
// grains then share. Only the patch's rim is traced over B's surface and split where it crosses
// B's edges, so that it is made of B's edges; edges inside the patch go with it (tracing them too
// would cut B's faces into slivers wherever A's and B's triangulations of a flat face differ).
// Edges of A lying on B outside any patch (an edge on a face) are traced as well. Returns whether
// all of it could be shared.
bool Complex::share_patch(std::int32_t a, std::int32_t b) {
  std::vector<std::uint32_t> near;
  for (std::uint32_t n : grain_nodes(a)) {
    if (!on_grain(n, b)) continue;
    for (std::uint32_t f : node_faces(n))
      if (face_of(faces_[f], a)) near.push_back(f);
  }
  std::sort(near.begin(), near.end());
  near.erase(std::unique(near.begin(), near.end()), near.end());

  auto on_b = [&](Vec3 p) { return closest_on_grain(p, b, kNone).dist < 2.0 * r_; };
  std::vector<std::uint32_t> patch;
  std::vector<std::uint64_t> edges;
  for (std::uint32_t f : near) {
    const Face& face = faces_[f];
    bool all = true;
    for (std::uint32_t n : face.v) all = all && on_grain(n, b);
    if (all && face.in == a && face.out == kPoreRegion && on_b(centroid(f))) patch.push_back(f);
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t u = face.v[k], w = face.v[(k + 1) % 3];
      if (on_grain(u, b) && on_grain(w, b) && !grain_has_edge(u, w, b) && on_b(0.5 * (pos_[u] + pos_[w])))
        edges.push_back(edge_key(u, w));
    }
  }
  if (patch.empty() && edges.empty()) return true;

  // The rim: patch sides (seen from outside A) whose other side is not in the patch, each a
  // chain that tracing splits.
  std::set<std::pair<std::uint32_t, std::uint32_t>> sides;
  double patch_area = 0.0;
  for (std::uint32_t f : patch) {
    const auto& v = faces_[f].v;
    for (int k = 0; k < 3; ++k) sides.emplace(v[k], v[(k + 1) % 3]);
    patch_area += norm(cross(pos_[v[1]] - pos_[v[0]], pos_[v[2]] - pos_[v[0]]));
  }
  std::vector<std::vector<std::uint32_t>> rim;
  std::unordered_set<std::uint64_t> inner;
  for (const auto& [p, q] : sides) {
    if (sides.count({q, p})) {
      inner.insert(edge_key(p, q));
    } else {
      rim.push_back({p, q});
      edges.push_back(edge_key(p, q));
    }
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  for (std::uint32_t f : patch) kill(f);

  for (const std::uint64_t e : edges) {
    const auto u = static_cast<std::uint32_t>(e >> 32), w = static_cast<std::uint32_t>(e);
    if (inner.count(e) || grain_has_edge(u, w, b)) continue;
    if (!trace_edge(u, w, a, b, rim)) return false;  // the join is undone (A is open)
  }
  return rim.empty() || fill_patch(rim, patch_area, a, b);
}

// Does node n have a face of grain g (alive: not a removed patch face)?
bool Complex::has_face_of(std::uint32_t n, std::int32_t g) const {
  for (std::uint32_t f : node_faces_[n])
    if (faces_[f].alive && face_of(faces_[f], g)) return true;
  return false;
}

// Walks A's edge u-w (both ends on B, the edge on B's surface) over B's faces from u: in the face
// of B at the current node that the edge's direction points into, the edge leaves through the
// opposite side, which is split there (or passed through at its end node when that is within tau).
// A's edge is split at the same node, so that edge and chain stay one; so are the rim chains.
bool Complex::trace_edge(std::uint32_t u, std::uint32_t w, std::int32_t a, std::int32_t b,
                         std::vector<std::vector<std::uint32_t>>& chains) {
  const Vec3 pu = pos_[u], pw = pos_[w];
  std::uint32_t c = u;
  for (int step = 0; step < 256; ++step) {
    if (grain_has_edge(c, w, b)) return true;
    const Vec3 d = pos_[w] - pos_[c];
    double best = -std::numeric_limits<double>::infinity(), best_s1 = 0.0, best_s2 = 0.0;
    std::uint32_t fa = 0, fb = 0;
    for (std::uint32_t f : node_faces(c)) {
      if (!face_of(faces_[f], b)) continue;
      const auto o = oriented(faces_[f], b);
      int k = 0;
      while (o[k] != c) ++k;
      const std::uint32_t na = o[(k + 1) % 3], nb = o[(k + 2) % 3];
      const Vec3 ea = pos_[na] - pos_[c], eb = pos_[nb] - pos_[c];
      Vec3 n = cross(ea, eb);
      const double nn = norm(n);
      if (nn == 0.0) continue;
      n = (1.0 / nn) * n;
      const Vec3 dp = d - dot(d, n) * n;
      const double ld = norm(dp);
      if (ld == 0.0) continue;
      const double s1 = dot(cross(ea, dp), n), s2 = dot(cross(dp, eb), n);
      const double score = std::min(s1 / (norm(ea) * ld), s2 / (norm(eb) * ld));
      if (score > best) {
        best = score;
        best_s1 = s1;
        best_s2 = s2;
        fa = na;
        fb = nb;
      }
    }
    if (best < -0.1) return false;  // the edge leaves B's surface
    const double s1 = std::max(best_s1, 0.0), s2 = std::max(best_s2, 0.0);
    if (s1 + s2 <= 0.0) return false;
    const Vec3 x = pos_[fa] + (s1 / (s1 + s2)) * (pos_[fb] - pos_[fa]);
    // Pass through an end of the crossed side when the crossing is that close to it (closer
    // than tau, and than a quarter of the side and of what is left of the edge, so that small
    // faces keep their shape), unless that node is on A's surface already: then a new node on
    // the side, unless that would come closer than min_sep to it or to the current node (a
    // sliver of A's or of B's there: give up).
    const double near = std::min({tau_, 0.25 * norm(pos_[fb] - pos_[fa]), 0.25 * norm(d)});
    std::uint32_t next = kNone;
    if (norm(x - pos_[fa]) < near && !has_face_of(fa, a)) next = fa;
    else if (norm(x - pos_[fb]) < near && !has_face_of(fb, a)) next = fb;
    if (next == kNone &&
        std::min({norm(x - pos_[fa]), norm(x - pos_[fb]), norm(x - pos_[c])}) < min_sep_)
      return false;
    const Vec3 pn = next == kNone ? x : pos_[next];
    if (norm(pw - pn) >= norm(pw - pos_[c])) return false;                // no progress
    if (norm(closest_on_segment(pn, pu, pw) - pn) > 2.0 * r_) return false;  // off the edge
    if (next == kNone) {
      const std::vector<std::int32_t> eg = edge_grains(fa, fb);
      if (std::binary_search(eg.begin(), eg.end(), a)) return false;
      next = add_node(x);
      split_edge(fa, fb, next);
    }
    split_edge(c, w, next);
    add_grain(next, a);  // also when only removed patch faces had the edge
    for (auto& chain : chains)
      for (std::size_t i = 0; i + 1 < chain.size(); ++i)
        if ((chain[i] == c && chain[i + 1] == w) || (chain[i] == w && chain[i + 1] == c)) {
          chain.insert(chain.begin() + static_cast<std::ptrdiff_t>(i + 1), next);
          break;
        }
    c = next;
  }
  return false;
}

// The faces of B inside the traced rim of A's patch (the rim seen from outside A: B's faces inside
// run the other way along it) become contact faces: inside B, outside A. Refused when the region
// leaks out of the rim (its area would not match the patch's), already belongs to a third grain,
// or holds a node that A still uses elsewhere (A's surface would touch itself there).
bool Complex::fill_patch(const std::vector<std::vector<std::uint32_t>>& rim, double patch_area,
                         std::int32_t a, std::int32_t b) {
  std::unordered_set<std::uint64_t> sides;
  std::unordered_set<std::uint32_t> rim_nodes;
  for (const auto& chain : rim)
    for (std::size_t i = 0; i + 1 < chain.size(); ++i) {
      if (!grain_has_edge(chain[i], chain[i + 1], b)) return false;
      sides.insert(edge_key(chain[i], chain[i + 1]));
      rim_nodes.insert(chain[i]);
      rim_nodes.insert(chain[i + 1]);
    }
  auto face_with = [&](std::uint32_t p, std::uint32_t q) -> std::int64_t {
    for (std::uint32_t f : edge_faces(p, q)) {
      if (!face_of(faces_[f], b)) continue;
      const auto o = oriented(faces_[f], b);
      for (int k = 0; k < 3; ++k)
        if (o[k] == p && o[(k + 1) % 3] == q) return f;
    }
    return -1;
  };
  std::vector<std::uint32_t> region, stack;
  std::unordered_set<std::uint32_t> seen;
  for (const auto& chain : rim)
    for (std::size_t i = 0; i + 1 < chain.size(); ++i) {
      const std::int64_t f = face_with(chain[i + 1], chain[i]);
      if (f < 0) return false;
      if (seen.insert(static_cast<std::uint32_t>(f)).second) stack.push_back(static_cast<std::uint32_t>(f));
    }
  while (!stack.empty()) {
    const std::uint32_t f = stack.back();
    stack.pop_back();
    region.push_back(f);
    if (region.size() > 16384) return false;
    const auto o = oriented(faces_[f], b);
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t p = o[k], q = o[(k + 1) % 3];
      if (sides.count(edge_key(p, q))) continue;
      const std::int64_t nf = face_with(q, p);
      if (nf < 0) return false;
      if (seen.insert(static_cast<std::uint32_t>(nf)).second) stack.push_back(static_cast<std::uint32_t>(nf));
    }
  }
  double region_area = 0.0;
  for (std::uint32_t f : region) {
    const Face& face = faces_[f];
    if (face.in != b || face.out != kPoreRegion) return false;
    for (std::uint32_t n : face.v)
      if (!rim_nodes.count(n) && has_face_of(n, a)) return false;
    region_area += norm(cross(pos_[face.v[1]] - pos_[face.v[0]], pos_[face.v[2]] - pos_[face.v[0]]));
  }
  if (region_area > 1.25 * patch_area || region_area < 0.8 * patch_area) return false;
  for (std::uint32_t f : region) set_outer(f, a);
  return true;
}

// Faces with the same three nodes (node merges and crossings next to each other can make a face
// of A and one of B coincide) are one contact face. Coinciding the same way round would mean the
// grains overlap.
void Complex::merge_coincident_faces() {
  std::map<std::array<std::uint32_t, 3>, std::uint32_t> by_nodes;
  for (std::uint32_t f = 0; f < faces_.size(); ++f) {
    if (!faces_[f].alive) continue;
    auto key = faces_[f].v;
    std::sort(key.begin(), key.end());
    const auto [it, inserted] = by_nodes.emplace(key, f);
    if (inserted) continue;
    Face& fg = faces_[it->second];
    Face& ff = faces_[f];
    bool opposite = false;
    for (int k = 0; k < 3; ++k)
      if (ff.v[0] == fg.v[k] && ff.v[1] == fg.v[(k + 2) % 3]) opposite = true;
    if (!opposite || fg.out != kPoreRegion || ff.out != kPoreRegion || fg.in == ff.in) {
      const Vec3 p = pos_[ff.v[0]];
      throw std::runtime_error("contact clean-up: grains " + std::to_string(fg.in) + " and " +
                               std::to_string(ff.in) + " overlap near (" + std::to_string(p.x) +
                               ", " + std::to_string(p.y) + ", " + std::to_string(p.z) + ") mm");
    }
    ff.alive = false;
    set_outer(it->second, ff.in);
  }
}

CleanSurfaces Complex::result(const Pack& pack) const {
  CleanSurfaces s;
  const std::size_t n_grains = pack.grains.size();
  std::vector<std::uint32_t> index(pos_.size(), kNone);
  for (const Face& f : faces_) {
    if (!f.alive) continue;
    SurfaceFace out{{}, f.in, f.out};
    for (int k = 0; k < 3; ++k) {
      std::uint32_t& i = index[f.v[k]];
      if (i == kNone) {
        i = static_cast<std::uint32_t>(s.nodes.size());
        s.nodes.push_back(pos_[f.v[k]]);
      }
      out.v[k] = i;
    }
    s.faces.push_back(out);
  }

  // Every grain closed: each directed edge of its outward faces once, and its reverse once.
  std::vector<std::tuple<std::int32_t, std::uint32_t, std::uint32_t>> directed;
  directed.reserve(s.faces.size() * 4);
  std::vector<std::vector<std::int32_t>> node_grains(s.nodes.size());
  for (const SurfaceFace& f : s.faces)
    for (std::int32_t g : {f.inner, f.outer}) {
      if (g == kPoreRegion) continue;
      const std::array<std::uint32_t, 3> o =
          g == f.inner ? f.v : std::array<std::uint32_t, 3>{f.v[0], f.v[2], f.v[1]};
      for (int k = 0; k < 3; ++k) {
        directed.emplace_back(g, o[k], o[(k + 1) % 3]);
        node_grains[o[k]].push_back(g);
      }
    }
  std::sort(directed.begin(), directed.end());
  for (std::size_t i = 0; i < directed.size(); ++i) {
    const auto& [g, p, q] = directed[i];
    const bool repeated = (i + 1 < directed.size() && directed[i + 1] == directed[i]);
    if (repeated || !std::binary_search(directed.begin(), directed.end(), std::tuple{g, q, p}))
      throw std::runtime_error("contact clean-up left the surface of grain " + std::to_string(g) +
                               " open or folded");
  }
  for (auto& gs : node_grains) {
    std::sort(gs.begin(), gs.end());
    if (std::unique(gs.begin(), gs.end()) - gs.begin() >= 2) ++s.contact_nodes;
  }
  for (const SurfaceFace& f : s.faces)
    if (f.outer != kPoreRegion) ++s.contact_faces;

  s.grain_volume.assign(n_grains, 0.0);
  for (const SurfaceFace& f : s.faces)
    for (std::int32_t g : {f.inner, f.outer}) {
      if (g == kPoreRegion) continue;
      const auto& c = pack.grains[static_cast<std::size_t>(g)].cg;
      const Vec3 o{c[0], c[1], c[2]};
      const double v6 = dot(s.nodes[f.v[0]] - o, cross(s.nodes[f.v[1]] - o, s.nodes[f.v[2]] - o));
      s.grain_volume[static_cast<std::size_t>(g)] += (g == f.inner ? v6 : -v6) / 6.0;
    }
  for (std::size_t g = 0; g < n_grains; ++g) {
    const double v0 = pack.grains[g].volume;
    s.max_volume_change = std::max(s.max_volume_change, std::abs(s.grain_volume[g] - v0) / v0);
  }

  std::vector<std::uint32_t> users(pos_.size(), 0);
  for (std::uint32_t node : input_node_) ++users[resolve(node)];
  for (std::size_t i = 0; i < input_node_.size(); ++i) {
    const std::uint32_t node = resolve(input_node_[i]);
    const Vec3 p = pos_[node];
    if (users[node] > 1 || p.x != pack.vertices[3 * i] || p.y != pack.vertices[3 * i + 1] ||
        p.z != pack.vertices[3 * i + 2])
      ++s.moved_nodes;
  }
  s.unresolved_contacts = unresolved_;
  s.separated_contacts = separated_;
  return s;
}

}  // namespace

std::vector<std::array<std::uint32_t, 3>> grain_surface(const CleanSurfaces& s, std::int32_t grain) {
  std::vector<std::array<std::uint32_t, 3>> out;
  for (const SurfaceFace& f : s.faces) {
    if (f.inner == grain) out.push_back(f.v);
    else if (f.outer == grain) out.push_back({f.v[0], f.v[2], f.v[1]});
  }
  return out;
}

// Sum of the solid angles of the faces seen from p (Van Oosterom and Strackee), over 4 pi.
double winding_number(const std::vector<Vec3>& nodes,
                      const std::vector<std::array<std::uint32_t, 3>>& surface, Vec3 p) {
  double sum = 0.0;
  for (const auto& t : surface) {
    const Vec3 a = nodes[t[0]] - p, b = nodes[t[1]] - p, c = nodes[t[2]] - p;
    const double la = norm(a), lb = norm(b), lc = norm(c);
    const double num = dot(a, cross(b, c));
    const double den = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la;
    sum += 2.0 * std::atan2(num, den);
  }
  return sum / (4.0 * std::numbers::pi);
}

Vec3 interior_point(const CleanSurfaces& s, std::int32_t grain, Vec3 hint) {
  const auto surface = grain_surface(s, grain);
  if (surface.empty()) throw std::runtime_error("grain " + std::to_string(grain) + " has no surface");
  auto clearance = [&](Vec3 p) {
    double d = std::numeric_limits<double>::infinity();
    for (const auto& t : surface)
      d = std::min(d, norm(closest_on_triangle(p, s.nodes[t[0]], s.nodes[t[1]], s.nodes[t[2]]) - p));
    return d;
  };
  // Volume and centroid from the tetrahedra against the first node.
  const Vec3 o = s.nodes[surface[0][0]];
  double volume = 0.0;
  Vec3 moment{};
  for (const auto& t : surface) {
    const Vec3 a = s.nodes[t[0]] - o, b = s.nodes[t[1]] - o, c = s.nodes[t[2]] - o;
    const double v = dot(a, cross(b, c)) / 6.0;
    volume += v;
    moment += (v / 4.0) * (a + b + c);
  }
  const double size = std::cbrt(std::abs(volume));
  std::vector<Vec3> candidates{hint};
  if (volume > 0.0) candidates.push_back(o + (1.0 / volume) * moment);
  std::vector<std::pair<double, std::size_t>> by_area;
  for (std::size_t i = 0; i < surface.size(); ++i) {
    const auto& t = surface[i];
    by_area.emplace_back(-norm(cross(s.nodes[t[1]] - s.nodes[t[0]], s.nodes[t[2]] - s.nodes[t[0]])), i);
  }
  std::sort(by_area.begin(), by_area.end());
  for (const auto& [minus_area2, i] : by_area) {
    const auto& t = surface[i];
    const Vec3 n = cross(s.nodes[t[1]] - s.nodes[t[0]], s.nodes[t[2]] - s.nodes[t[0]]);
    const Vec3 c = (1.0 / 3.0) * (s.nodes[t[0]] + s.nodes[t[1]] + s.nodes[t[2]]);
    const double step = std::sqrt(-minus_area2);
    for (double f : {0.3, 0.1, 0.03}) candidates.push_back(c - (f * step / norm(n)) * n);
  }
  Vec3 best{};
  double best_clearance = 0.0;
  for (const Vec3& p : candidates) {
    if (winding_number(s.nodes, surface, p) < 0.5) continue;
    const double d = clearance(p);
    if (d >= 0.1 * size) return p;
    if (d > best_clearance) {
      best = p;
      best_clearance = d;
    }
  }
  if (best_clearance > 0.0) return best;
  throw std::runtime_error("no point found inside the cleaned surface of grain " + std::to_string(grain));
}

CleanSurfaces clean_contacts(const Pack& pack, double merge_radius) {
  if (!(merge_radius > 0.0) || !std::isfinite(merge_radius))
    throw std::invalid_argument("clean_contacts: merge radius must be positive and finite");
  double extent[3] = {0.0, 0.0, 0.0};
  for (std::size_t i = 0; i + 2 < pack.vertices.size(); i += 3)
    for (int k = 0; k < 3; ++k) extent[k] = std::max(extent[k], std::abs(pack.vertices[i + static_cast<std::size_t>(k)]));
  exactinit(0, 0, 0, 2.0 * extent[0] + 1.0, 2.0 * extent[1] + 1.0, 2.0 * extent[2] + 1.0);
  Complex complex(pack, merge_radius);
  complex.clean_up_contacts();
  complex.merge_coincident_faces();
  return complex.result(pack);
}

}  // namespace s3d

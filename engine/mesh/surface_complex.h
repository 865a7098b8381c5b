// The surface complex of the contact clean-up (contact_cleanup.h): the grains' surfaces as one
// set of faces over shared nodes, the edits that join, split and separate them, and the checks
// that accept or undo each edit. Internal to engine/mesh.
//
// Data and bookkeeping: surface_complex.cpp. Transactions and their checks (an edit is kept only
// if no new face meets another face in a way the faces it replaced did not): complex_checks.cpp.
// The edits, pair by pair (join, snap, share a patch, separate) and the final merge of coincident
// faces: contact_edits.cpp.
#pragma once

#include <tuple>
#include <vector>

#include "cleanup_geometry.h"
#include "contact_cleanup.h"
#include "settle3d/pack.h"
#include "visit_stamps.h"

namespace s3d::cleanup {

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
  std::vector<std::tuple<double, std::uint64_t, std::uint64_t>> near_edge_pairs(std::int32_t a, std::int32_t b);
  void split_crossing_edges(std::int32_t a, std::int32_t b, Placement placement);
  bool edge_of_only(std::uint64_t e, std::int32_t g, std::int32_t h) const;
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
    face_seen_.grow_to(faces_.size());
    face_seen_.next();  // was a bare increment: after 2^32 queries stale marks skipped faces
    grid_.visit(lo, hi, [&](std::uint32_t f) {
      if (!faces_[f].alive || !face_seen_.mark(f)) return;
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
  mutable VisitStamps face_seen_;  // per face, to visit each face once per query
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

// Mean edge length of the pack's grains (the scale of the complex's face grid).
double mean_edge_length(const Pack& pack);

}  // namespace s3d::cleanup

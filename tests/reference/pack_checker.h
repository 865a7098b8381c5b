// An independent checker for finished packs (s3d::Pack), for the tests. Header-only.
//
// Why independent: the engine decides contacts with its own kernels, grids and tolerances; a
// test that asked the engine's code whether the engine's pack is valid would repeat its mistakes.
// This checker reads only the Pack data (vertices, shared triangles, box, sides mode) and decides
// with the exact predicates of exact_predicates.h and the references of triangle_intersection.h.
// Nothing from the engine's libraries or kernels/ is used beyond the Vec3 value type.
//
// Two checks:
//  - check_interpenetration: no two grains overlap by more than a tolerance. Each grain is
//    shrunk about its own solid centroid so that no surface point moves inward by more than
//    rel_depth x its diameter; the shrunk surfaces must then not share a single point (exact
//    test), and neither shrunk grain may lie inside the other. Grains that merely touch pass
//    with any allowed rel_depth (>= 1e-12); grains that overlap deeper than about
//    rel_depth x (D_a + D_b) at their outermost points fail (less along faces close to the
//    centroid, see shrink_factor).
//  - check_resting: every grain touches something (another grain, the floor or, without
//    periodic sides, a side wall) within tol_rel x its diameter; reports which, where, and the
//    nearest grain for messages. With cg_inside_support a test can then ask whether a grain's
//    centre of gravity projects inside the support polygon of its contacts.
//
// Definitions used throughout:
//  - centroid: the solid centre of gravity of the closed mesh (divergence theorem over the
//    signed tetrahedra of its triangles), computed here from the vertices;
//  - diameter D = 2 x the largest centroid-to-vertex distance (the diameter of the smallest
//    centroid-centred sphere that holds the grain). It is the usual diameter for centrally
//    symmetric grains (spheres, ellipsoids, plates) and lies within [true diameter, 2 x true
//    diameter] for any grain, and it needs no O(n^2) vertex-pair search for 10k-vertex meshes;
//  - periodic sides: the pack repeats with periods size_x along x and size_z along z; a grain is
//    compared with the images of the others shifted by -1, 0, +1 periods in x and z.
//
// Cost: a sweep-and-prune over grain bounds (x-sorted), then per candidate pair a second sweep
// over the triangle bounds near the overlap of the two grains; only triangle pairs whose bounds
// overlap reach the exact test. Measured on ~2,000 grains of 80 triangles (PackCheckerCost in
// pack_checker_test.cpp, -O2, one core): check_interpenetration under 0.1 s, check_resting
// 0.2-0.5 s.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "kernels/vec3.h"
#include "settle3d/pack.h"
#include "tests/reference/exact_predicates.h"
#include "tests/reference/triangle_intersection.h"

namespace s3d::ref {

using kern::Vec3;

// ---------------------------------------------------------------------------------------------
// Results
// ---------------------------------------------------------------------------------------------

inline constexpr std::size_t kMaxReportedPairs = 10;
inline constexpr std::uint32_t kNoGrain = std::numeric_limits<std::uint32_t>::max();

// Grain b is taken at its periodic image shifted by (shift_x * size_x, 0, shift_z * size_z)
// (both shifts 0 without periodic sides).
struct GrainPair {
  std::uint32_t a = 0, b = 0;
  int shift_x = 0, shift_z = 0;
};

struct PackCheck {
  std::size_t offending_pairs = 0;
  std::vector<GrainPair> first;           // the first kMaxReportedPairs offenders, for messages
  std::vector<std::uint32_t> bad_meshes;  // enclosed volume <= 0: inside-out or open mesh
  std::size_t grain_pairs_tested = 0;     // pairs whose bounds overlapped
  std::size_t triangle_pairs_tested = 0;  // exact triangle-triangle tests run
  bool ok() const { return offending_pairs == 0 && bad_meshes.empty(); }
  std::string message() const;
};

enum class ContactKind { grain, floor, wall };

// Side walls, in the order of GrainContacts::wall_gap.
enum Wall : int { kWallXLow = 0, kWallXHigh = 1, kWallZLow = 2, kWallZHigh = 3 };

struct ContactPoint {
  Vec3 point;  // in the grain's own frame (not the neighbour's periodic image)
  ContactKind kind = ContactKind::grain;
  std::uint32_t other = kNoGrain;  // grain id for kind == grain; a Wall for kind == wall
  double gap = 0.0;                // distance behind this point (0 when the surfaces intersect)
};

struct GrainContacts {
  Vec3 centroid;
  double diameter = 0.0;
  double tolerance = 0.0;  // tol_rel x diameter: "touching" means a gap at most this
  double floor_gap = 0.0;  // lowest vertex y minus floor y (negative: below the floor)
  // Distance from the wall inward to the grain's extreme vertex (negative: through the wall);
  // +infinity with periodic sides.
  std::array<double, 4> wall_gap{};
  // Nearest other grain (or periodic image): the exact mesh-to-mesh distance (up to double
  // rounding) whenever that is within the search radius (check_resting's search_rel x diameter),
  // otherwise +infinity / kNoGrain.
  double nearest_grain_gap = std::numeric_limits<double>::infinity();
  std::uint32_t nearest_grain = kNoGrain;

  bool on_floor = false;
  std::array<bool, 4> on_wall{};
  std::vector<std::uint32_t> touching_grains;  // ascending, unique
  // Clustered per source (each neighbour, the floor, each wall): points of one source closer
  // than 1e-6 x diameter are one contact.
  std::vector<ContactPoint> contacts;

  bool touches_anything() const {
    return on_floor || !touching_grains.empty() ||
           std::any_of(on_wall.begin(), on_wall.end(), [](bool b) { return b; });
  }
  std::vector<Vec3> contact_positions() const {
    std::vector<Vec3> out;
    out.reserve(contacts.size());
    for (const ContactPoint& c : contacts) out.push_back(c.point);
    return out;
  }
};

struct ContactCheck {
  std::vector<GrainContacts> grains;           // indexed by grain id
  std::size_t untouched = 0;                   // grains touching nothing within tolerance
  std::vector<std::uint32_t> first_untouched;  // the first kMaxReportedPairs of them
  bool ok() const { return untouched == 0; }
  std::string message() const;
};

// ---------------------------------------------------------------------------------------------
// Geometry helpers
// ---------------------------------------------------------------------------------------------

struct Box3 {
  Vec3 lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
          std::numeric_limits<double>::infinity()};
  Vec3 hi{-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
          -std::numeric_limits<double>::infinity()};

  void add(const Vec3& p) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  void add(const Box3& b) {
    add(b.lo);
    add(b.hi);
  }
  // Rounding is monotone, so the shifted bounds of a point set are exactly the bounds of the
  // shifted points: inclusive overlap tests on shifted boxes lose no touching pair.
  Box3 shifted(const Vec3& d) const { return {lo + d, hi + d}; }
  Box3 grown(double r) const { return {lo - Vec3{r, r, r}, hi + Vec3{r, r, r}}; }
  bool contains(const Box3& b) const {
    return lo.x <= b.lo.x && lo.y <= b.lo.y && lo.z <= b.lo.z && b.hi.x <= hi.x && b.hi.y <= hi.y &&
           b.hi.z <= hi.z;
  }
};

inline bool overlap_yz(const Box3& a, const Box3& b) {
  return a.lo.y <= b.hi.y && b.lo.y <= a.hi.y && a.lo.z <= b.hi.z && b.lo.z <= a.hi.z;
}
inline bool overlap(const Box3& a, const Box3& b) {
  return a.lo.x <= b.hi.x && b.lo.x <= a.hi.x && overlap_yz(a, b);
}
inline Box3 intersection(const Box3& a, const Box3& b) {
  return {{std::max(a.lo.x, b.lo.x), std::max(a.lo.y, b.lo.y), std::max(a.lo.z, b.lo.z)},
          {std::min(a.hi.x, b.hi.x), std::min(a.hi.y, b.hi.y), std::min(a.hi.z, b.hi.z)}};
}
// Euclidean lower bound of the distance between any point of a and any point of b.
inline double gap(const Box3& a, const Box3& b) {
  const double dx = std::max({0.0, a.lo.x - b.hi.x, b.lo.x - a.hi.x});
  const double dy = std::max({0.0, a.lo.y - b.hi.y, b.lo.y - a.hi.y});
  const double dz = std::max({0.0, a.lo.z - b.hi.z, b.lo.z - a.hi.z});
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

// Calls f(i, j) once for every unordered pair of overlapping boxes (inclusive bounds), by
// sweeping along x: only boxes whose x-intervals are open at the same time are compared.
template <class F>
void sweep_and_prune(const std::vector<Box3>& boxes, F&& f) {
  std::vector<std::uint32_t> order(boxes.size());
  for (std::uint32_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return boxes[a].lo.x < boxes[b].lo.x || (boxes[a].lo.x == boxes[b].lo.x && a < b);
  });
  std::vector<std::uint32_t> active;
  for (const std::uint32_t k : order) {
    const Box3& bk = boxes[k];
    std::size_t keep = 0;
    for (const std::uint32_t m : active) {
      if (boxes[m].hi.x < bk.lo.x) continue;  // closed before bk opened: never again
      active[keep++] = m;
      if (overlap_yz(bk, boxes[m])) f(m, k);
    }
    active.resize(keep);
    active.push_back(k);
  }
}

// Calls f(i, j) for overlapping pairs with i from a and j from b (never two of the same list),
// until f returns false. Same sweep, with one active list per side.
template <class F>
bool sweep_cross(const std::vector<Box3>& a, const std::vector<Box3>& b, F&& f) {
  auto sorted = [](const std::vector<Box3>& boxes) {
    std::vector<std::uint32_t> order(boxes.size());
    for (std::uint32_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::uint32_t x, std::uint32_t y) {
      return boxes[x].lo.x < boxes[y].lo.x || (boxes[x].lo.x == boxes[y].lo.x && x < y);
    });
    return order;
  };
  const std::vector<std::uint32_t> oa = sorted(a), ob = sorted(b);
  std::vector<std::uint32_t> active_a, active_b;
  std::size_t ia = 0, ib = 0;
  // Compares one newly opened box with the other side's active list, dropping expired ones.
  auto visit = [](const Box3& box, const std::vector<Box3>& others,
                  std::vector<std::uint32_t>& active, auto&& report) {
    std::size_t keep = 0;
    bool go_on = true;
    for (std::size_t n = 0; n < active.size(); ++n) {
      const std::uint32_t m = active[n];
      if (others[m].hi.x < box.lo.x) continue;
      active[keep++] = m;
      if (go_on && overlap_yz(box, others[m])) go_on = report(m);
    }
    active.resize(keep);
    return go_on;
  };
  while (ia < oa.size() || ib < ob.size()) {
    const bool take_a = ib == ob.size() || (ia < oa.size() && a[oa[ia]].lo.x <= b[ob[ib]].lo.x);
    if (take_a) {
      const std::uint32_t k = oa[ia++];
      if (!visit(a[k], b, active_b, [&](std::uint32_t m) { return f(k, m); })) return false;
      active_a.push_back(k);
    } else {
      const std::uint32_t k = ob[ib++];
      if (!visit(b[k], a, active_a, [&](std::uint32_t m) { return f(m, k); })) return false;
      active_b.push_back(k);
    }
  }
  return true;
}

// Generalised winding number of a closed, outward-oriented mesh about p: 1 inside, 0 outside
// (sum of signed solid angles, Van Oosterom & Strackee). Robust in double as long as p is not
// within rounding distance of the surface; it is only evaluated at a grain's centroid against a
// neighbour whose surface does not cross it, so p is at least the grain's inradius away.
inline double winding_number(const Vec3& p, const std::vector<Vec3>& v,
                             const std::vector<std::array<std::uint32_t, 3>>& triangles,
                             const Vec3& offset) {
  double total = 0.0;
  for (const auto& t : triangles) {
    const Vec3 a = v[t[0]] + offset - p, b = v[t[1]] + offset - p, c = v[t[2]] + offset - p;
    const double la = kern::norm(a), lb = kern::norm(b), lc = kern::norm(c);
    const double det = kern::dot(a, kern::cross(b, c));
    const double den =
        la * lb * lc + kern::dot(a, b) * lc + kern::dot(b, c) * la + kern::dot(c, a) * lb;
    total += 2.0 * std::atan2(det, den);
  }
  return total / (4.0 * std::numbers::pi);
}

// Solid centroid and enclosed volume by the divergence theorem: the mesh is a signed sum of
// tetrahedra (reference point, triangle); each contributes its volume at its own centroid.
// The reference point is the vertex mean, which keeps the products well scaled far from the
// origin. Returns the vertex mean when the volume is not positive (the caller flags the mesh).
inline Vec3 solid_centroid(const std::vector<Vec3>& v,
                           const std::vector<std::array<std::uint32_t, 3>>& triangles,
                           double& volume) {
  Vec3 mean{};
  for (const Vec3& p : v) mean += p;
  mean = (1.0 / static_cast<double>(v.size())) * mean;
  double six_volume = 0.0;
  Vec3 weighted{};
  for (const auto& t : triangles) {
    const Vec3 a = v[t[0]] - mean, b = v[t[1]] - mean, c = v[t[2]] - mean;
    const double w = kern::dot(a, kern::cross(b, c));
    six_volume += w;
    weighted += w * (a + b + c);  // tetrahedron centroid (0 + a + b + c) / 4, times 4
  }
  volume = six_volume / 6.0;
  if (!(six_volume > 0.0)) return mean;
  return mean + (1.0 / (4.0 * six_volume)) * weighted;
}

// Shrink factor for check_interpenetration: a point at distance r from the centroid moves by
// (1 - f) r <= (1 - f) D / 2, so f = 1 - 2 rel_depth bounds every move by rel_depth x D. Points
// nearer the centroid (the faces of a flat mica plate) move less, so overlap normal to such
// faces is tolerated less: the check is never more lenient than rel_depth x D per grain.
inline double shrink_factor(double rel_depth) { return 1.0 - 2.0 * rel_depth; }

namespace pack_detail {

struct Grain {
  const std::vector<std::array<std::uint32_t, 3>>* tris = nullptr;  // its own triangles
  std::vector<Vec3> v;    // vertices, world frame
  std::vector<Box3> tri;  // bounds of each triangle
  Box3 box;
  Vec3 centroid;
  double volume = 0.0;
  double diameter = 0.0;
};

// Reads every grain, computes centroid and diameter from the original mesh, then scales the
// vertices about the centroid by `scale` (1: unchanged).
inline std::vector<Grain> load_grains(const Pack& pack, double scale) {
  const std::size_t n = pack.grains.size();
  // The layout is checked here rather than trusted: each grain's vertices follow the previous
  // grain's, as many as its shape has.
  std::size_t total = 0;
  for (std::size_t g = 0; g < n; ++g) {
    if (pack.grains[g].shape >= pack.shapes.size()) throw std::invalid_argument("pack_checker: shape index out of range");
    const PackShape& shape = pack.shapes[pack.grains[g].shape];
    if (shape.vertex_count == 0 || shape.triangles.empty())
      throw std::invalid_argument("pack_checker: grains without vertices or triangles");
    if (pack.grains[g].first_vertex != total) throw std::invalid_argument("pack_checker: first_vertex out of order");
    total += shape.vertex_count;
  }
  if (pack.vertices.size() != 3 * total) {
    throw std::invalid_argument("pack_checker: vertices.size() != 3 x the grains' vertex counts");
  }
  for (const PackShape& shape : pack.shapes)
    for (const auto& t : shape.triangles) {
      if (t[0] >= shape.vertex_count || t[1] >= shape.vertex_count || t[2] >= shape.vertex_count) {
        throw std::invalid_argument("pack_checker: triangle index out of range");
      }
    }
  std::vector<Grain> grains(n);
  for (std::size_t g = 0; g < n; ++g) {
    Grain& gr = grains[g];
    const std::size_t nv = pack.vertex_count(g);
    gr.tris = &pack.triangles_of(g);
    gr.v.resize(nv);
    for (std::uint32_t i = 0; i < nv; ++i) {
      const auto p = pack.vertex(g, i);
      gr.v[i] = {p[0], p[1], p[2]};
    }
    gr.centroid = solid_centroid(gr.v, *gr.tris, gr.volume);
    double r2 = 0.0;
    for (const Vec3& p : gr.v) r2 = std::max(r2, kern::norm2(p - gr.centroid));
    gr.diameter = 2.0 * std::sqrt(r2);
    if (scale != 1.0) {
      for (Vec3& p : gr.v) p = gr.centroid + scale * (p - gr.centroid);
    }
    gr.tri.resize(gr.tris->size());
    for (std::size_t t = 0; t < gr.tris->size(); ++t) {
      Box3 b;
      for (int k = 0; k < 3; ++k) b.add(gr.v[(*gr.tris)[t][k]]);
      gr.tri[t] = b;
      gr.box.add(b);
    }
  }
  return grains;
}

inline Triangle triangle_of(const Grain& g, const std::array<std::uint32_t, 3>& t,
                            const Vec3& offset) {
  return {g.v[t[0]] + offset, g.v[t[1]] + offset, g.v[t[2]] + offset};
}

// Periodic images considered: offsets of -1, 0, +1 periods in x and z (only 0 without periodic
// sides). Index 0 is always the unshifted grain.
struct Image {
  int sx = 0, sz = 0;
  Vec3 offset;
};
inline std::vector<Image> images(const Pack& pack) {
  std::vector<Image> out{{0, 0, {}}};
  if (pack.scene.sides != SidesMode::periodic) return out;
  const double lx = pack.scene.box_size[0], lz = pack.scene.box_size[2];
  for (int sx = -1; sx <= 1; ++sx) {
    for (int sz = -1; sz <= 1; ++sz) {
      if (sx != 0 || sz != 0) out.push_back({sx, sz, {sx * lx, 0.0, sz * lz}});
    }
  }
  return out;
}

// Every candidate pair "grain a against grain b at image `image`" whose bounds (each grown by
// its own margin) overlap, each geometric configuration exactly once. The sweep runs over the
// grains and those periodic images that can reach any grain at all; a pair is kept only from an
// unshifted grain a to b at an image with b > a (or b == a at a positive shift: a grain wider
// than the period touching its own image), which drops the mirrored duplicate (b, a, -shift).
template <class F>
void candidate_pairs(const std::vector<Grain>& grains, const std::vector<Image>& imgs,
                     const std::vector<double>& margin, F&& f) {
  struct Item {
    std::uint32_t grain;
    std::uint32_t image;
  };
  std::vector<Item> items;
  std::vector<Box3> boxes;
  Box3 all;
  for (std::uint32_t g = 0; g < grains.size(); ++g) {
    items.push_back({g, 0});
    boxes.push_back(grains[g].box.grown(margin[g]));
    all.add(boxes.back());
  }
  for (std::uint32_t k = 1; k < imgs.size(); ++k) {
    for (std::uint32_t g = 0; g < grains.size(); ++g) {
      const Box3 b = grains[g].box.grown(margin[g]).shifted(imgs[k].offset);
      if (!overlap(b, all)) continue;  // this image reaches no grain
      items.push_back({g, k});
      boxes.push_back(b);
    }
  }
  sweep_and_prune(boxes, [&](std::uint32_t i, std::uint32_t j) {
    Item p = items[i], q = items[j];
    if (p.image != 0 && q.image != 0) return;
    if (p.image != 0) std::swap(p, q);  // p is the unshifted one
    if (q.image == 0 && q.grain < p.grain) std::swap(p, q);
    const Image& im = imgs[q.image];
    const bool positive = im.sx > 0 || (im.sx == 0 && im.sz > 0);
    if (q.grain < p.grain && q.image != 0) return;  // its mirror (q, p, -shift) is kept
    if (q.grain == p.grain && !positive) return;    // self-image: keep one of +-shift
    f(p.grain, q.grain, im);
  });
}

}  // namespace pack_detail

// ---------------------------------------------------------------------------------------------
// check_interpenetration
// ---------------------------------------------------------------------------------------------

// rel_depth in [1e-12, 0.5): tolerated inward move of each grain's surface, as a fraction of its
// diameter (see shrink_factor). The lower limit keeps the shrinkage well above the rounding of
// coordinates (a 0.1 mm grain 10 mm from the origin: 1e-13 mm against ~1e-15 mm), without which
// exactly touching grains could not be told from overlapping ones.
inline PackCheck check_interpenetration(const Pack& pack, double rel_depth) {
  if (!(rel_depth >= 1e-12 && rel_depth < 0.5)) {
    throw std::invalid_argument("check_interpenetration: rel_depth must be in [1e-12, 0.5)");
  }
  using namespace pack_detail;
  PackCheck out;
  const std::vector<Grain> grains = load_grains(pack, shrink_factor(rel_depth));
  for (std::uint32_t g = 0; g < grains.size(); ++g) {
    if (!(grains[g].volume > 0.0)) out.bad_meshes.push_back(g);
  }
  const std::vector<Image> imgs = images(pack);

  std::vector<std::uint32_t> la, lb;
  std::vector<Box3> ba, bb;
  auto interpenetrate = [&](const Grain& a, const Grain& b, const Vec3& off) {
    // Only triangles inside the overlap of the two grain bounds can meet.
    // Only triangles inside the overlap of the two grain bounds can meet; one more round against
    // the bounds of the triangles found on the other side tightens that for oblique contacts.
    const Box3 bbox = b.box.shifted(off);
    const Box3 region = intersection(a.box, bbox);
    la.clear(), lb.clear(), ba.clear(), bb.clear();
    Box3 near_a, near_b;
    for (std::uint32_t t = 0; t < a.tri.size(); ++t)
      if (overlap(a.tri[t], region)) la.push_back(t), near_a.add(a.tri[t]);
    for (std::uint32_t t = 0; t < b.tri.size(); ++t) {
      const Box3 tb = b.tri[t].shifted(off);
      if (overlap(tb, region)) lb.push_back(t), near_b.add(tb);
    }
    const Box3 tight = intersection(near_a, near_b);
    std::size_t keep = 0;
    for (const std::uint32_t t : la) {
      if (overlap(a.tri[t], tight)) la[keep++] = t, ba.push_back(a.tri[t]);
    }
    la.resize(keep);
    keep = 0;
    for (const std::uint32_t t : lb) {
      const Box3 tb = b.tri[t].shifted(off);
      if (overlap(tb, tight)) lb[keep++] = t, bb.push_back(tb);
    }
    lb.resize(keep);
    bool crossing = false;
    sweep_cross(ba, bb, [&](std::uint32_t i, std::uint32_t j) {
      ++out.triangle_pairs_tested;
      crossing =
          triangles_intersect(triangle_of(a, (*a.tris)[la[i]], {}), triangle_of(b, (*b.tris)[lb[j]], off));
      return !crossing;
    });
    if (crossing) return true;
    // Surfaces apart: either the grains are apart, or one lies wholly inside the other. A
    // grain's centroid is inside it and, the surfaces being disjoint, as far from the other's
    // surface as from its own, so its winding number is a clean 0 or 1.
    if (bbox.contains(a.box) && winding_number(a.centroid, b.v, *b.tris, off) > 0.5) return true;
    if (a.box.contains(bbox) && winding_number(b.centroid + off, a.v, *a.tris, {}) > 0.5) return true;
    return false;
  };

  const std::vector<double> no_margin(grains.size(), 0.0);
  candidate_pairs(grains, imgs, no_margin, [&](std::uint32_t i, std::uint32_t j, const Image& im) {
    ++out.grain_pairs_tested;
    if (!interpenetrate(grains[i], grains[j], im.offset)) return;
    ++out.offending_pairs;
    if (out.first.size() < kMaxReportedPairs) out.first.push_back({i, j, im.sx, im.sz});
  });
  // The sweep visits pairs in sweep order; report the lowest ids first for stable messages.
  std::sort(out.first.begin(), out.first.end(), [](const GrainPair& x, const GrainPair& y) {
    return std::tie(x.a, x.b, x.shift_x, x.shift_z) < std::tie(y.a, y.b, y.shift_x, y.shift_z);
  });
  return out;
}

// ---------------------------------------------------------------------------------------------
// check_resting
// ---------------------------------------------------------------------------------------------

namespace pack_detail {

// A lower bound of the distance between two triangles (up to rounding): how far one lies
// entirely on one side of the other's plane, the larger of the two ways round; 0 or negative
// when neither plane separates them.
inline double plane_separation(const Triangle& s, const Triangle& t) {
  auto one_way = [](const Triangle& p, const Triangle& q) {
    const Vec3 n = kern::normalized(kern::cross(p.b - p.a, p.c - p.a));
    const double d0 = kern::dot(q.a - p.a, n), d1 = kern::dot(q.b - p.a, n),
                 d2 = kern::dot(q.c - p.a, n);
    return std::max(std::min({d0, d1, d2}), -std::max({d0, d1, d2}));
  };
  return std::max(one_way(s, t), one_way(t, s));
}

// Adds p to the contacts of one source unless a contact of the same source lies within
// `merge` of it (then keeps the smaller gap at the existing point).
inline void add_contact(std::vector<ContactPoint>& contacts, const ContactPoint& c, double merge) {
  for (ContactPoint& e : contacts) {
    if (e.kind == c.kind && e.other == c.other && kern::norm(e.point - c.point) <= merge) {
      e.gap = std::min(e.gap, c.gap);
      return;
    }
  }
  contacts.push_back(c);
}

inline constexpr double kClusterRel = 1e-6;  // contacts closer than this x diameter are one

}  // namespace pack_detail

// tol_rel: a gap of at most tol_rel x the grain's diameter counts as touching. search_rel: the
// nearest grain is reported exactly when it is within search_rel x diameter (for messages only;
// it costs distance evaluations, so it is kept small).
//
// Contact points. For every triangle pair of two grains within the tolerance: the midpoint of
// the closest pair, plus the midpoint of every vertex-face and edge-edge feature pair of the two
// triangles that is itself within the tolerance. The extra points matter for face-on-face and
// edge-on-face contacts, where the closest pair is not unique and one point per triangle pair
// would understate the support polygon. For the floor and the walls: every vertex within the
// tolerance, at the midpoint between it and its foot on the plane.
inline ContactCheck check_resting(const Pack& pack, double tol_rel, double search_rel = 0.1) {
  if (!(tol_rel >= 0.0) || !(search_rel >= 0.0)) {
    throw std::invalid_argument("check_resting: tolerances must be >= 0");
  }
  using namespace pack_detail;
  ContactCheck out;
  const std::vector<Grain> grains = load_grains(pack, 1.0);
  const std::vector<Image> imgs = images(pack);
  const bool periodic = pack.scene.sides == SidesMode::periodic;
  const auto& org = pack.scene.box_origin;
  const auto& size = pack.scene.box_size;
  const double inf = std::numeric_limits<double>::infinity();

  out.grains.resize(grains.size());
  std::vector<double> tol(grains.size()), search(grains.size());
  for (std::size_t g = 0; g < grains.size(); ++g) {
    GrainContacts& c = out.grains[g];
    c.centroid = grains[g].centroid;
    c.diameter = grains[g].diameter;
    c.tolerance = tol[g] = tol_rel * grains[g].diameter;
    search[g] = std::max(tol[g], search_rel * grains[g].diameter);
  }

  // Floor and side walls: plane distances of the vertices.
  for (std::size_t g = 0; g < grains.size(); ++g) {
    GrainContacts& c = out.grains[g];
    const Box3& b = grains[g].box;
    const double merge = kClusterRel * c.diameter;
    c.floor_gap = b.lo.y - org[1];
    if (periodic) {
      c.wall_gap = {inf, inf, inf, inf};
    } else {
      c.wall_gap = {b.lo.x - org[0], org[0] + size[0] - b.hi.x, b.lo.z - org[2],
                    org[2] + size[2] - b.hi.z};
    }
    c.on_floor = c.floor_gap <= tol[g];
    for (int w = 0; w < 4; ++w) c.on_wall[w] = c.wall_gap[w] <= tol[g];
    for (const Vec3& p : grains[g].v) {
      const double fy = p.y - org[1];
      if (fy <= tol[g]) {
        add_contact(
            c.contacts,
            {{p.x, 0.5 * (p.y + org[1]), p.z}, ContactKind::floor, kNoGrain, std::max(fy, 0.0)},
            merge);
      }
      if (periodic) continue;
      const std::array<double, 4> wg = {p.x - org[0], org[0] + size[0] - p.x, p.z - org[2],
                                        org[2] + size[2] - p.z};
      const std::array<Vec3, 4> foot = {Vec3{org[0], p.y, p.z}, Vec3{org[0] + size[0], p.y, p.z},
                                        Vec3{p.x, p.y, org[2]}, Vec3{p.x, p.y, org[2] + size[2]}};
      for (int w = 0; w < 4; ++w) {
        if (wg[w] <= tol[g]) {
          add_contact(c.contacts,
                      {0.5 * (p + foot[w]), ContactKind::wall, static_cast<std::uint32_t>(w),
                       std::max(wg[w], 0.0)},
                      merge);
        }
      }
    }
  }

  // Grain pairs, in two passes. Pass 1 finds every triangle pair within the tolerance (contacts;
  // that also gives the exact nearest grain of every grain that touches one). Pass 2 searches
  // farther, up to search_rel x diameter, but only for grains that touch no grain, so a valid
  // pack pays for contacts only. Triangle pairs are taken in ascending order of their bounds'
  // gap, so pass 2 stops as soon as no remaining pair can come nearer.
  struct Candidate {
    double lower;
    std::uint32_t ta, tb;
  };
  std::vector<Candidate> cand;
  std::vector<std::uint32_t> la, lb;
  std::vector<char> hunting(grains.size(), 0);  // pass 2: still looking for the nearest grain
  auto scan_pair = [&](std::uint32_t i, std::uint32_t j, const Vec3& off,
                       const std::vector<double>& reach_of, bool contacts) {
    const Grain& a = grains[i];
    const Grain& b = grains[j];
    GrainContacts& ca = out.grains[i];
    GrainContacts& cb = out.grains[j];
    // Triangles within reach of the other grain's bounds, then of the bounds of the triangles
    // kept on the other side (which tightens the lists a lot for oblique contacts).
    const double reach = std::max(reach_of[i], reach_of[j]);
    la.clear(), lb.clear(), cand.clear();
    const Box3 bbox = b.box.shifted(off).grown(reach);
    Box3 near_a, near_b;
    for (std::uint32_t t = 0; t < a.tri.size(); ++t) {
      if (overlap(a.tri[t], bbox)) la.push_back(t), near_a.add(a.tri[t]);
    }
    near_a = near_a.grown(reach);
    for (std::uint32_t t = 0; t < b.tri.size(); ++t) {
      const Box3 tb = b.tri[t].shifted(off);
      if (overlap(tb, near_a)) lb.push_back(t), near_b.add(tb);
    }
    near_b = near_b.grown(reach);
    std::size_t keep = 0;
    for (const std::uint32_t t : la) {
      if (overlap(a.tri[t], near_b)) la[keep++] = t;
    }
    la.resize(keep);
    for (const std::uint32_t ta : la) {
      for (const std::uint32_t tb : lb) {
        const double lower = gap(a.tri[ta], b.tri[tb].shifted(off));
        if (lower <= reach) cand.push_back({lower, ta, tb});
      }
    }
    std::sort(cand.begin(), cand.end(), [](const Candidate& x, const Candidate& y) {
      return std::tie(x.lower, x.ta, x.tb) < std::tie(y.lower, y.ta, y.tb);
    });
    bool touched_a = false, touched_b = false;
    const double pass1_reach = std::max(tol[i], tol[j]);
    const double slack = 1e-12 * (a.diameter + b.diameter);  // >> rounding of plane distances
    for (const Candidate& k : cand) {
      // How near a triangle pair must be to matter: within the tolerance (pass 1), or nearer
      // than the best found so far for a grain still hunting (pass 2; -1: not hunting).
      auto bound_for = [&](std::uint32_t g, const GrainContacts& c) {
        if (contacts) return tol[g];
        return hunting[g] ? std::min(c.nearest_grain_gap, search[g]) : -1.0;
      };
      const double bound = std::max(bound_for(i, ca), bound_for(j, cb));
      if (k.lower > bound) break;  // sorted: no later pair can be useful either
      if (!contacts && k.lower <= pass1_reach) continue;  // pass 1 measured it already
      const Triangle s = triangle_of(a, (*a.tris)[k.ta], {});
      const Triangle t = triangle_of(b, (*b.tris)[k.tb], off);
      // Bounds of nearby triangles overlap a lot; a separating plane (either triangle's own)
      // is a much tighter lower bound and culls most pairs before the distance is computed.
      if (plane_separation(s, t) - slack > bound) continue;
      const TriangleDistance d = triangle_distance(s, t);
      if (d.distance <= search[i] && d.distance < ca.nearest_grain_gap) {
        ca.nearest_grain_gap = d.distance, ca.nearest_grain = j;
      }
      if (d.distance <= search[j] && d.distance < cb.nearest_grain_gap) {
        cb.nearest_grain_gap = d.distance, cb.nearest_grain = i;
      }
      if (!contacts) continue;
      const bool to_a = d.distance <= tol[i], to_b = d.distance <= tol[j];
      if (!to_a && !to_b) continue;
      // Contact points are stored in each grain's own frame: b's points shift back by -off.
      auto record = [&](const Vec3& p, double g) {
        if (to_a && g <= tol[i]) {
          add_contact(ca.contacts, {p, ContactKind::grain, j, g}, kClusterRel * ca.diameter);
        }
        if (to_b && g <= tol[j]) {
          add_contact(cb.contacts, {p - off, ContactKind::grain, i, g}, kClusterRel * cb.diameter);
        }
      };
      record(0.5 * (d.p + d.q), d.distance);
      for (const FeaturePair& f : triangle_feature_pairs(s, t)) {
        record(0.5 * (f.p + f.q), f.distance);
      }
      touched_a = touched_a || to_a;
      touched_b = touched_b || to_b;
    }
    if (touched_a) ca.touching_grains.push_back(j);
    if (touched_b) cb.touching_grains.push_back(i);
  };
  candidate_pairs(grains, imgs, tol, [&](std::uint32_t i, std::uint32_t j, const Image& im) {
    scan_pair(i, j, im.offset, tol, /*contacts=*/true);
  });
  std::vector<double> hunt_reach(grains.size(), 0.0);
  bool any_hunting = false;
  for (std::size_t g = 0; g < grains.size(); ++g) {
    hunting[g] = out.grains[g].touching_grains.empty();
    if (hunting[g]) hunt_reach[g] = search[g], any_hunting = true;
  }
  if (any_hunting) {
    candidate_pairs(grains, imgs, hunt_reach,
                    [&](std::uint32_t i, std::uint32_t j, const Image& im) {
                      if (hunting[i] || hunting[j])
                        scan_pair(i, j, im.offset, hunt_reach, /*contacts=*/false);
                    });
  }

  for (std::uint32_t g = 0; g < grains.size(); ++g) {
    GrainContacts& c = out.grains[g];
    std::sort(c.touching_grains.begin(), c.touching_grains.end());
    c.touching_grains.erase(std::unique(c.touching_grains.begin(), c.touching_grains.end()),
                            c.touching_grains.end());
    if (!c.touches_anything()) {
      ++out.untouched;
      if (out.first_untouched.size() < kMaxReportedPairs) out.first_untouched.push_back(g);
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Support polygon
// ---------------------------------------------------------------------------------------------

// The vertical projection of cg lies in the convex hull of the contacts' horizontal (x, z)
// projections, inclusive within tol (a length). False unless the contacts include three
// non-collinear (x, z) points (exact orientation), since a grain on one point or a line of
// points cannot be statically supported. The hull is built with exact orientations, so duplicate
// and collinear points are dropped exactly; only the final "within tol" uses doubles.
inline bool cg_inside_support(const std::vector<Vec3>& contacts_xz_points, Vec3 cg, double tol) {
  struct P {
    double u, v;  // x, z
  };
  std::vector<P> p;
  p.reserve(contacts_xz_points.size());
  for (const Vec3& c : contacts_xz_points) p.push_back({c.x, c.z});
  std::sort(p.begin(), p.end(),
            [](const P& a, const P& b) { return a.u < b.u || (a.u == b.u && a.v < b.v); });
  p.erase(std::unique(p.begin(), p.end(),
                      [](const P& a, const P& b) { return a.u == b.u && a.v == b.v; }),
          p.end());
  if (p.size() < 3) return false;
  auto turn = [](const P& a, const P& b, const P& c) {
    return exact::orient2d(a.u, a.v, b.u, b.v, c.u, c.v);
  };
  // Andrew's monotone chain: counterclockwise hull in (x, z), collinear points dropped.
  std::vector<P> hull(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && turn(hull[k - 2], hull[k - 1], p[i]) <= 0) --k;
    hull[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && turn(hull[k - 2], hull[k - 1], p[i]) <= 0) --k;
    hull[k++] = p[i];
  }
  hull.resize(k - 1);  // the last point repeats the first
  if (hull.size() < 3) return false;

  const P c{cg.x, cg.z};
  bool inside = true;
  for (std::size_t i = 0; i < hull.size() && inside; ++i) {
    inside = turn(hull[i], hull[(i + 1) % hull.size()], c) >= 0;
  }
  if (inside) return true;
  // Outside: accept if within tol of the boundary.
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const P& a = hull[i];
    const P& b = hull[(i + 1) % hull.size()];
    const double du = b.u - a.u, dv = b.v - a.v;
    const double len2 = du * du + dv * dv;
    double t = ((c.u - a.u) * du + (c.v - a.v) * dv) / len2;
    t = std::clamp(t, 0.0, 1.0);
    const double eu = a.u + t * du - c.u, ev = a.v + t * dv - c.v;
    best = std::min(best, std::sqrt(eu * eu + ev * ev));
  }
  return best <= tol;
}

// ---------------------------------------------------------------------------------------------
// Messages
// ---------------------------------------------------------------------------------------------

inline std::string PackCheck::message() const {
  std::ostringstream s;
  if (ok()) {
    s << "no interpenetration (" << grain_pairs_tested << " grain pairs, " << triangle_pairs_tested
      << " triangle pairs tested)";
    return s.str();
  }
  if (!bad_meshes.empty()) {
    s << bad_meshes.size() << " grain meshes enclose no positive volume (first: " << bad_meshes[0]
      << "); ";
  }
  s << offending_pairs << " interpenetrating grain pairs";
  if (!first.empty()) {
    s << ", first:";
    for (const GrainPair& p : first) {
      s << ' ' << p.a << '-' << p.b;
      if (p.shift_x != 0 || p.shift_z != 0) {
        s << "[image " << p.shift_x << ',' << p.shift_z << ']';
      }
    }
  }
  return s.str();
}

inline std::string ContactCheck::message() const {
  std::ostringstream s;
  if (ok()) return "every grain touches something";
  s << untouched << " grains touch nothing within tolerance; first:";
  for (const std::uint32_t g : first_untouched) {
    const GrainContacts& c = grains[g];
    s << "\n  grain " << g << ": floor gap " << c.floor_gap;
    if (c.nearest_grain != kNoGrain) {
      s << ", nearest grain " << c.nearest_grain << " at " << c.nearest_grain_gap;
    } else {
      s << ", no grain within the search radius";
    }
    s << " (tolerance " << c.tolerance << ")";
  }
  return s.str();
}

}  // namespace s3d::ref

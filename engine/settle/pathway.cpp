#include "pathway.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <numbers>

#include "kernels/edge_normal.h"
#include "kernels/tolerances.h"
#include "support_polygon.h"

namespace s3d {
namespace {

constexpr double kPi = std::numbers::pi;

// Relative slack of the drop bound of the blocked-motion search (run()): cg_drop is exact to
// ~1e-16 of the grain size.
constexpr double kDropBoundSlackRel = 1e-12;

// Smallest angle in (0, 2 pi) where a cos t + b sin t = c, for a function that starts above c
// (a > c); +inf if it never gets there.
double first_crossing(double a, double b, double c) {
  const double r = std::sqrt(a * a + b * b);
  if (!(r > 0.0) || std::fabs(c) > r) return std::numeric_limits<double>::infinity();
  const double beta = std::atan2(b, a), alpha = std::acos(std::clamp(c / r, -1.0, 1.0));
  double best = std::numeric_limits<double>::infinity();
  for (double t : {beta - alpha, beta + alpha}) {
    t = std::fmod(t, 2.0 * kPi);
    if (t <= 0.0) t += 2.0 * kPi;
    if (t > 0.0 && t < best) best = t;
  }
  return best;
}

// Vector v turned about unit axis a by t: v_par + v_perp cos t + (a x v) sin t. Returns the
// coefficients of its y component: y(t) = y0 + yc cos t + ys sin t.
struct TrigY {
  double y0, yc, ys;
};
TrigY turning_y(Vec3 v, Vec3 a) {
  const Vec3 par = kern::dot(v, a) * a;
  const Vec3 perp = v - par;
  return {par.y, perp.y, kern::cross(a, v).y};
}

// Where a turn about `axis` must stop at the latest: the CG at the bottom of its circle (beyond
// it the turn would raise the CG; u: the CG relative to a point of the axis, across the axis).
double bottom_of_circle(Vec3 u, Vec3 axis) {
  const TrigY cgy = turning_y(u, axis);
  const double angle = first_crossing(cgy.yc, cgy.ys, -std::sqrt(cgy.yc * cgy.yc + cgy.ys * cgy.ys));
  return std::isfinite(angle) ? angle : kPi;
}

// A support whose normal belongs to the grain (a settled vertex on one of its faces) turns with
// it; past horizontal it cannot push (docs/pathway.md): the angle at which its normal's y reaches
// -kReleaseNormalY, or +inf. A support that does not bear now (a side contact) never limits.
double release_angle(const Contact& c, Vec3 axis) {
  if (!c.normal_moves) return std::numeric_limits<double>::infinity();
  const TrigY ny = turning_y(c.normal, axis);
  if (!(ny.y0 + ny.yc > kern::kReleaseNormalY)) return std::numeric_limits<double>::infinity();
  return first_crossing(ny.yc, ny.ys, -kern::kReleaseNormalY - ny.y0);
}

// An unstable balance with no slope to go by (apex on apex on a level surface, a ridge across a
// level axis) tips in a direction fixed by the grain's index: the golden angle apart from grain
// to grain, never a random draw (the same pack whatever the thread count).
Vec3 golden_direction(std::uint64_t index) {
  const double angle = 2.399963229728653 * static_cast<double>(index);  // golden angle, rad
  return {std::cos(angle), 0.0, std::sin(angle)};
}

}  // namespace

void turn_grain(FallingGrain& grain, const RotationAxis& axis, double angle) {
  const Eigen::AngleAxisd turn(angle, to_eigen(axis.direction));
  const Eigen::Quaterniond q(turn);
  const Vec3 cg = axis.origin + to_vec3(q * to_eigen(grain.cg() - axis.origin));
  grain.set_pose(q * grain.orientation(), cg);
}

Pathway::Pathway(const Processes& processes, const Boundary& boundary, GridView& view, VerticalDrop& drop,
                 std::optional<std::uint64_t> trace_grain, KernelVariant kernels, bool sweep_first_try)
    : processes_(processes), boundary_(boundary), drop_(drop), trace_grain_(trace_grain) {
  if (processes.rotation) {
    finder_.emplace(view, boundary_, kernels);
    sweep_.emplace(view, boundary_, kernels, sweep_first_try);
  }
}

void Pathway::fall(FallingGrain& grain, PathwayResult& result) {
  const DropResult hit = drop_.drop(grain);
  grain.set_cg({grain.cg().x, hit.cg_y, grain.cg().z});
  ++result.translations;
  if (on_move) on_move(grain);
}

// Pivot (eq. 7): about the horizontal axis through the contact, perpendicular to the vertical
// plane through the contact and the CG, turning so that the CG goes down.
bool Pathway::pivot_motion(const FallingGrain& grain, const Contact& c, Motion& m) const {
  const double size = grain.spec().prototype.sieve_diameter;
  Vec3 r = grain.cg() - c.point;
  r.y = 0.0;
  if (!(kern::norm(r) > kern::kBalanceRel * size)) {
    // CG straight above the contact (apex on apex): an unstable balance. The grain tips the way
    // the surface under it slopes; on a level surface, a direction fixed by the grain's index.
    r = {c.normal.x, 0.0, c.normal.z};
    if (!(kern::norm(r) > kern::kLevelRel)) r = golden_direction(grain.spec().index);
  }
  m.axis.origin = c.point;
  m.axis.direction = kern::normalized(Vec3{r.z, 0.0, -r.x});  // y x r: turning lowers the CG
  finish_pivot(grain, c, m);
  return m.lever > 0.0;
}

// Lever, descent rate and angle limits of a pivot whose axis is already set.
void Pathway::finish_pivot(const FallingGrain& grain, const Contact& c, Motion& m) const {
  const Vec3 u = grain.cg() - c.point;
  const Vec3 ua = u - kern::dot(u, m.axis.direction) * m.axis.direction;
  m.lever = kern::norm(ua);
  m.descent = -kern::cross(m.axis.direction, ua).y;
  m.max_angle = std::min(bottom_of_circle(ua, m.axis.direction), release_angle(c, m.axis.direction));
}

// Turning about the axis must move every touching feature pair apart, not into each other. Each
// pair is probed at a small angle (kSeparationProbe): its signed distance must not go negative.
// A probe, not a first-order test: a pair that slides along its contact (v . n = 0) can still
// curve into it (a point's circle bends towards the axis; an edge turning about an axis close
// to it can stay tangent to another edge and cross it), which the kernels, rightly treating the
// start as grazing, would not report. Distances are taken relative to the axis origin.
bool Pathway::separates(const FallingGrain& grain, const Motion& m) const {
  const double size = grain.spec().prototype.sieve_diameter;
  const double floor = -kern::kSeparationSlackRel * size;
  const Eigen::AngleAxisd turn(kern::kSeparationProbe, to_eigen(m.axis.direction));
  const Eigen::Matrix3d r = turn.toRotationMatrix();
  const Vec3 o = m.axis.origin;
  auto turned = [&](Vec3 p) { return to_vec3(r * to_eigen(p - o)); };  // relative to o
  const Topology& topo = grain.topology();
  for (const TouchingPair& p : pairs_) {
    double gap = 0.0;
    switch (p.kind) {
      case TouchingPair::Kind::vertex_plane:
        gap = kern::dot(p.n, turned(grain.vertex(p.m0)) - (p.s0 - o));
        break;
      case TouchingPair::Kind::plane_vertex: {
        const Triangle& t = topo.triangles[p.m0];
        const Vec3 a = turned(grain.vertex(t.v[0])), b = turned(grain.vertex(t.v[1])),
                   c = turned(grain.vertex(t.v[2]));
        gap = kern::dot(kern::normalized(kern::cross(b - a, c - a)), (p.s0 - o) - a);
        break;
      }
      case TouchingPair::Kind::edge_edge: {
        const Vec3 a = turned(grain.vertex(p.m0)), b = turned(grain.vertex(p.m1));
        const Vec3 e = p.s1 - p.s0;
        const Vec3 d = kern::edge_contact_normal(b - a, e, p.n, kern::norm(b - a), kern::norm(e));
        gap = kern::dot(kern::normalized(d), a - (p.s0 - o));
        break;
      }
    }
    if (gap < floor) return false;
  }
  return true;
}

// Pivot about contact i with the axis that lowers the CG fastest among those that let every
// other contact separate: start from the steepest-descent axis and project out, one by one, the
// directions that would push a contact in (a . ((c - p) x n) >= 0 for each contact c).
bool Pathway::constrained_pivot(const FallingGrain& grain, std::size_t i, Motion& m) const {
  const Contact& p = contacts_[i];
  const double size = grain.spec().prototype.sieve_diameter;
  const Vec3 d = grain.cg() - p.point;
  const Vec3 g = kern::cross(d, Vec3{0, 1, 0});  // descent rate of the CG is a . g (want < 0)
  Vec3 a = kern::normalized(-1.0 * g);
  // Project out pushing directions, keeping a margin on the separating side so that no contact
  // is left grazing (separates() probes the result).
  for (int pass = 0; pass < 3; ++pass) {
    for (const Contact& c : contacts_) {
      const Vec3 h = kern::cross(c.point - p.point, c.normal);
      const double hn = kern::norm(h);
      if (!(hn > kern::kContactMergeRel * size)) continue;  // on the axis through p
      const double ah = kern::dot(a, h);
      if (ah < kern::kPivotMargin * hn) a += ((kern::kPivotMargin * hn - ah) / (hn * hn)) * h;
    }
    a = kern::normalized(a);
  }
  if (!(kern::norm(a) > 0.0)) return false;
  m.axis.origin = p.point;
  m.axis.direction = a;
  if (!(kern::dot(m.axis.direction, g) < -kern::kDescentRel * kern::norm(g)) || !separates(grain, m)) return false;
  finish_pivot(grain, p, m);
  return m.lever > 0.0;
}

// Hinge (eq. 8): about the axis through two contacts, turning so that the CG goes down.
bool Pathway::hinge_motion(const FallingGrain& grain, const Contact& c1, const Contact& c2, Motion& m) const {
  const double size = grain.spec().prototype.sieve_diameter;
  Vec3 a = c2.point - c1.point;
  if (!(kern::norm(a) > kern::kBalanceRel * size)) return false;
  a = kern::normalized(a);
  const Vec3 u0 = grain.cg() - c1.point;
  const Vec3 foot = c1.point + kern::dot(u0, a) * a;
  const Vec3 u = grain.cg() - foot;
  double descent = kern::cross(a, u).y;
  if (descent > 0.0) {
    a = -1.0 * a;
    descent = -descent;
  }
  if (!(descent < -kern::kTorqueRel * kern::norm(u))) {
    // No torque about this axis: the CG lies in the vertical plane through it. Below the axis
    // the grain would hang (it cannot, for convex grains on supports that push up); above it, it
    // is balanced on a ridge, an unstable balance like apex on apex: it tips the way the
    // surfaces under it slope (the contacts' mean normal across the axis), else in a direction
    // fixed by the grain's index. Either sense lowers the CG, at second order.
    if (!(u.y > 0.0)) return false;
    Vec3 w = c1.normal + c2.normal;
    w.y = 0.0;
    w -= kern::dot(w, a) * a;
    if (!(kern::norm(w) > kern::kLevelRel)) {
      w = golden_direction(grain.spec().index);
      w -= kern::dot(w, a) * a;
      if (!(kern::norm(w) > kern::kLevelRel)) return false;  // a vertical axis: the grain spins, it does not tip
    }
    if (kern::dot(kern::cross(a, u), w) < 0.0) a = -1.0 * a;
    descent = 0.0;
  }
  m.axis.origin = c1.point;
  m.axis.direction = a;
  m.lever = kern::norm(u);
  m.descent = -descent;
  m.max_angle = std::min({bottom_of_circle(u, a), release_angle(c1, a), release_angle(c2, a)});
  // For a tilted axis the CG's projection moves along the edge as the grain turns; once it
  // passes an end, that end would have to pull: the hinge becomes a pivot (next decision).
  const double ex = c2.point.x - c1.point.x, ez = c2.point.z - c1.point.z;
  const double ee = ex * ex + ez * ez;
  if (ee > 0.0) {
    const Vec3 w = kern::cross(a, u);
    const double tf = ((foot.x - c1.point.x) * ex + (foot.z - c1.point.z) * ez) / ee;
    const double tc = (u.x * ex + u.z * ez) / ee, ts = (w.x * ex + w.z * ez) / ee;
    // tau(t) = tf + tc cos t + ts sin t, now inside (0, 1).
    const double tau0 = tf + tc;
    if (tau0 > 0.0 && tau0 < 1.0) {
      m.max_angle = std::min(m.max_angle, first_crossing(-tc, -ts, tf));             // tau -> 0
      m.max_angle = std::min(m.max_angle, first_crossing(tc, ts, 1.0 - tf));         // tau -> 1
    }
  }
  return true;
}

// How far the grain can turn by the motion before its first contact (or its limit); 0 when it
// is blocked at once.
double Pathway::free_angle(const FallingGrain& grain, const Motion& m, double enough) {
  const double size = grain.spec().prototype.sieve_diameter;
  const double tol = kern::kContactRelTol * size;
  if (!(m.max_angle * m.lever > tol) || !separates(grain, m)) return 0.0;
  const SweepResult hit = sweep_->sweep(grain, m.axis, m.max_angle, contacts_, enough);
  const double angle = std::min(hit.angle, m.max_angle);
  if (trace_)
    trace("  turn about %.9g %.9g %.9g dir %.6f %.6f %.6f, up to %.6g rad, lever %.4g mm: contact at %.6g rad (kind %d, other %u)",
          m.axis.origin.x, m.axis.origin.y, m.axis.origin.z, m.axis.direction.x, m.axis.direction.y, m.axis.direction.z,
          m.max_angle, m.lever, hit.angle, int(hit.kind), hit.other);
  return angle * m.lever > tol ? angle : 0.0;
}

// The smallest angle at which the motion has brought the CG down by `drop` (+inf: never). Its
// height is y0 + yc cos t + ys sin t (turning_y), so the drop is yc (1 - cos t) - ys sin t.
double Pathway::angle_to_drop(const FallingGrain& grain, const Motion& m, double drop) {
  const TrigY y = turning_y(grain.cg() - m.axis.origin, m.axis.direction);
  return first_crossing(y.yc, y.ys, y.yc - drop);
}

double Pathway::cg_drop(const FallingGrain& grain, const Motion& m, double angle) {
  const Eigen::AngleAxisd turn(angle, to_eigen(m.axis.direction));
  const Vec3 cg = m.axis.origin + to_vec3(turn * to_eigen(grain.cg() - m.axis.origin));
  return grain.cg().y - cg.y;
}

bool Pathway::try_turn(FallingGrain& grain, const Motion& m) {
  const double angle = free_angle(grain, m);
  if (!(angle > 0.0)) return false;
  turn_grain(grain, m.axis, angle);
  if (on_move) on_move(grain);
  return true;
}


bool Pathway::slides_off(const std::vector<Vec3>& points, const std::vector<int>& hull, Vec3 cg) const {
  if (!processes_.sliding || hull.size() < 3) return false;
  // The contact plane (section 11) is that of a contact triangle under the CG. With more than
  // three contacts several triangles of support-polygon corners hold the CG's projection; the
  // grain rests on the flattest of them, so it slides only if even that one is too steep.
  auto side = [](Vec3 o, Vec3 a, Vec3 p) { return (a.x - o.x) * (p.z - o.z) - (a.z - o.z) * (p.x - o.x); };
  double flattest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < hull.size(); ++i)
    for (std::size_t j = i + 1; j < hull.size(); ++j)
      for (std::size_t k = j + 1; k < hull.size(); ++k) {
        const Vec3 a = points[hull[i]], b = points[hull[j]], c = points[hull[k]];
        const double s0 = side(a, b, cg), s1 = side(b, c, cg), s2 = side(c, a, cg);
        const bool holds = (s0 >= 0.0 && s1 >= 0.0 && s2 >= 0.0) || (s0 <= 0.0 && s1 <= 0.0 && s2 <= 0.0);
        if (holds) flattest = std::min(flattest, contact_plane_slope(a, b, c));
      }
  // The CG is inside the polygon (the grain is stable), so some corner triangle holds it; if
  // rounding on an edge left none, there is nothing steeper to go by than the polygon's fan.
  if (!std::isfinite(flattest)) flattest = contact_plane_slope(points[hull[0]], points[hull[1]], points[hull[2]]);
  return flattest > processes_.friction_angle_deg * kPi / 180.0;
}

void Pathway::trace(const char* format, ...) {
  if (!trace_lines_) return;
  char buf[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buf, sizeof buf, format, args);
  va_end(args);
  trace_lines_->emplace_back(buf);
}

void Pathway::trace_contacts(const FallingGrain& grain, const PathwayResult& result) {
  trace("grain %llu move %u: cg %.9g %.9g %.9g, %zu contacts", (unsigned long long)grain.spec().index,
        result.translations + result.rotations, grain.cg().x, grain.cg().y, grain.cg().z, contacts_.size());
  for (const Contact& c : contacts_)
    trace("  contact kind %d other %u at %.9g %.9g %.9g n %.4f %.4f %.4f moves %d", int(c.kind), c.other, c.point.x,
          c.point.y, c.point.z, c.normal.x, c.normal.y, c.normal.z, int(c.normal_moves));
}

// The floor or a side wall settles a grain where the scene says they stop it (the paper's rule).
bool Pathway::stopped_by_box() const {
  bool on_floor = false, on_wall = false;
  for (const Contact& c : contacts_) {
    on_floor |= c.kind == ContactKind::floor;
    on_wall |= c.kind == ContactKind::wall;
  }
  return (on_floor && processes_.floor == FloorMode::stop) || (on_wall && processes_.sides == SidesMode::stop);
}

// Blocked at once: the other contacts do not let the grain tip the nearest way. Tries motions that
// lower the CG while every current contact separates (to first order): pivots whose axis is turned
// away from the blocking contacts, and hinges through any two contacts. Of the most promising few,
// turns the one that brings the CG down the most before its first contact (a motion that is free
// only for a hair's breadth would just hand the grain back and forth between two contacts).
bool Pathway::turn_the_freest(FallingGrain& grain, const std::vector<const Contact*>& supports, double size) {
  std::vector<Motion> others;
  Motion m;
  for (std::size_t i = 0; i < supports.size(); ++i) {
    if (constrained_pivot(grain, i, m)) others.push_back(m);
    for (std::size_t j = i + 1; j < supports.size(); ++j)
      if (hinge_motion(grain, *supports[i], *supports[j], m)) others.push_back(m);
  }
  std::stable_sort(others.begin(), others.end(), [](const Motion& x, const Motion& y) { return x.descent > y.descent; });
  double best_drop = kern::kContactRelTol * size;
  double best_angle = 0.0;
  const Motion* best = nullptr;
  for (std::size_t k = 0; k < others.size() && k < 8; ++k) {
    // The CG comes down all the way to the motion's limit (max_angle is at most the bottom of
    // its circle), so no turn brings it lower than the whole turn would: a motion that cannot
    // beat the best drop so far is not swept. The slack is far above cg_drop's rounding, so
    // the choice is the one sweeping every motion makes.
    if (!(cg_drop(grain, others[k], others[k].max_angle) > best_drop - kDropBoundSlackRel * size)) {
      if (trace_) trace("  motion %zu: its whole turn cannot beat the best drop so far (%.6g mm), not swept", k, best_drop);
      continue;
    }
    // Only a turn past the angle at which the CG has come down by best_drop can win, so the
    // sweep may stop at any contact before it (RotationSweep::sweep's `enough`). Such an early
    // answer is only taken as a rejection when its drop is clearly short; otherwise the full
    // sweep decides.
    const double enough = std::min(others[k].max_angle, angle_to_drop(grain, others[k], best_drop));
    double angle = free_angle(grain, others[k], enough);
    if (!(angle > 0.0)) continue;
    double drop = cg_drop(grain, others[k], angle);
    if (angle <= enough && !(drop <= best_drop - kDropBoundSlackRel * size)) {
      angle = free_angle(grain, others[k]);
      if (!(angle > 0.0)) continue;
      drop = cg_drop(grain, others[k], angle);
    }
    if (drop > best_drop) {
      best_drop = drop;
      best_angle = angle;
      best = &others[k];
    }
  }
  if (!best) return false;
  turn_grain(grain, best->axis, best_angle);
  if (on_move) on_move(grain);
  return true;
}

// Fall, then pivot and hinge on the grains below until the support polygon holds the CG
// (paper section 11), the grain slides off, jams or reaches the step cap.
PathwayResult Pathway::run(FallingGrain& grain) {
  trace_ = trace_lines_ && trace_grain_ && *trace_grain_ == grain.spec().index;
  PathwayResult result;
  fall(grain, result);
  if (!processes_.rotation) return result;  // "t" models settle at the first contact

  const double size = grain.spec().prototype.sieve_diameter;
  const double tol = kern::kContactRelTol * size;
  std::vector<Vec3> points;
  std::vector<const Contact*> supports;
  // Progress: over every window of kern::kCreepWindow moves the CG must come down by at least
  // kern::kCreepRel x the grain size. A grain that only creeps (turning by tiny angles between the
  // contacts of a face it leans on: the model has no sliding along faces) is stuck, not moving.
  double window_start_y = grain.cg().y;
  while (true) {
    const std::uint32_t moves = result.translations + result.rotations;
    if (moves >= processes_.max_steps) {
      result.forced_stop = true;
      return result;
    }
    if (moves % kern::kCreepWindow == 0) {
      if (moves > 0 && window_start_y - grain.cg().y < kern::kCreepRel * size) {
        result.outcome = Outcome::removed_jammed;
        return result;
      }
      window_start_y = grain.cg().y;
    }
    finder_->find(grain, contacts_, pairs_);
    if (trace_) trace_contacts(grain, result);
    if (stopped_by_box()) return result;

    // The support polygon is made of all contact points, as in the paper (section 5): a grain
    // may lean on a steep or even slightly overhanging face, or on a frictionless wall. It falls
    // again only when no contact bears on a face from below (section 11).
    supports.clear();
    points.clear();
    bool bears = false;
    for (const Contact& c : contacts_) {
      supports.push_back(&c);
      points.push_back(c.point);
      bears |= c.normal.y > kern::kReleaseNormalY;
    }
    if (!bears) {
      // No contact clearly bears: try to fall. The drop applies the same facing tests to every
      // feature pair, so it is the judge: if it cannot move, something does bear.
      const double before = grain.cg().y;
      fall(grain, result);
      if (before - grain.cg().y > tol) continue;
      grain.set_cg({grain.cg().x, before, grain.cg().z});
      if (contacts_.empty()) {
        result.outcome = Outcome::removed_jammed;
        return result;
      }
    }
    const SupportDecision d = decide_support(points, grain.cg(), tol);
    if (d.kind == SupportDecision::Kind::stable) {
      if (slides_off(points, d.hull, grain.cg())) result.outcome = Outcome::removed_sliding;
      return result;
    }
    // Tip about the nearest part of the support polygon; if that is blocked at once, try the
    // other pivots and hinges, most torque first.
    Motion m;
    bool turned = false;
    if (d.kind == SupportDecision::Kind::hinge && hinge_motion(grain, *supports[d.a], *supports[d.b], m))
      turned = try_turn(grain, m);
    else if (pivot_motion(grain, *supports[d.a], m))
      turned = try_turn(grain, m);
    if (!turned && !turn_the_freest(grain, supports, size)) {
      result.outcome = Outcome::removed_jammed;
      return result;
    }
    ++result.rotations;
  }
}

}  // namespace s3d

// The moving grain's leading features (vertices, triangles or edges) indexed for the rotation
// sweep's pair search: each with its extent along the rotation axis (z), its radial extent about
// the axis and its angular arc. A settled feature meets a moving one only if their axial ranges
// meet (every point keeps z while it turns), their radial ranges meet (and keeps its radius), and
// the moving arc, turned by at most the best angle so far, reaches the settled arc.
//
// Layout: structure-of-arrays, bucketed by the low end of the axial range (a counting sort into
// about two items per bucket, built in linear time every sweep). A query scans the buckets that
// can hold a low end in [a - longest, b] (an item meeting [a, b] has lo <= b and lo >= a - its
// length) and tests all three extents of each item in one branch-free pass, then hands the
// survivors to the caller in bucket order (deterministic). The tests only prune: the kernels
// decide, and an item passed on that cannot meet just costs a kernel lane.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <vector>

#include "angular_arc.h"
#include "kernels/simd_isa.h"

namespace s3d {

// Slack of the scan's reach below a query's low end, relative to the largest |z| plus the longest
// item (dimensionless): covers the rounding of a - longest, an ulp or so of the coordinates.
inline constexpr double kAxialReachSlackRel = 1e-12;

// A settled feature's extents, for a query.
struct FeatureExtent {
  double zlo, zhi;    // axial
  double rlo, rhi;    // radial
  AngularArc arc;     // angular (full: no pruning by angle)
};

class AxialIndex {
 public:
  void clear() { staged_.clear(); }
  void add(std::uint32_t item, double zlo, double zhi, double rlo, double rhi, const AngularArc& arc) {
    // Full arcs get an infinite span: the angular test then always passes.
    staged_.push_back({zlo, zhi, rlo, rhi, arc.full ? 0.0 : wrapped(arc.lo),
                       arc.full ? std::numeric_limits<double>::infinity() : arc.span, item, 0});
  }
  // Call once after the last add().
  void build();
  // The instruction set of the scan loop (simd_isa.h).
  void set_isa(kern::Isa isa) { isa_ = isa; }
  std::size_t size() const { return count_; }

  // Calls f(item) for each item whose axial range meets q's widened by tol, whose radial range
  // meets q's widened by tol, and whose arc turned by up to `turn` reaches q's arc.
  template <class F>
  void visit(const FeatureExtent& q, double tol, double turn, F&& f) {
    std::size_t first, last;
    if (!test(q, tol, turn, first, last)) return;
    // The survivors first listed without a branch per entry (which pass is unpredictable).
    const double* pass = pass_.data();
    std::uint32_t* hits = hits_.data();
    std::size_t n = 0;
    // In blocks of kBlock (the range is padded, test()): a fixed inner trip count, so that the
    // loop's exit is not mispredicted at every query's own length.
    for (std::size_t i = first; i < last; i += kBlock)
      for (std::size_t j = 0; j < kBlock; ++j) {
        hits[n] = item_[i + j];
        n += pass[i + j - first] != 0.0;
      }
    for (std::size_t k = 0; k < n; ++k) f(hits[k]);
  }

 private:
  // The entries a query must look at, [first, last), and the tests' verdicts on them in pass_.
  // The range is rounded up to whole blocks of kBlock: the entries past the query's last bucket
  // fail its axial test (their lo lies in a later bucket, so above b: the bucket is monotonic in
  // lo), and build() pads the arrays with entries that fail every query.
  bool test(const FeatureExtent& q, double tol, double turn, std::size_t& first, std::size_t& last) {
    if (count_ == 0) return false;
    const double a = q.zlo - tol, b = q.zhi + tol;
    first = start_[bucket(a - reach_)];
    last = start_[bucket(b) + 1];
    last = first + ((last - first + kBlock - 1) / kBlock) * kBlock;
    const bool q_full = q.arc.full;
    const double qlo = q_full ? 0.0 : wrapped(q.arc.lo), qspan = q_full ? 0.0 : q.arc.span;
    if (pass_.size() < last - first) {
      pass_.resize(last - first);
      hits_.resize(last - first);
    }
    scan(first, last, a, b, q.rlo - tol, q.rhi + tol, q_full ? 1.0 : 0.0, qlo, qspan, turn);
    return true;
  }

  // The three tests over entries [first, last) into pass_, as 0/1 doubles so that GCC
  // vectorises the loop (the restrict-qualified parameters tell it the arrays do not overlap).
  void scan(std::size_t first, std::size_t last, double a, double b, double rlo, double rhi, double q_full,
            double qlo, double qspan, double turn) {
    kern::isa_pick(isa_, scan_baseline, scan_avx2, scan_avx512)(lo_.data() + first, hi_.data() + first, rlo_.data() + first, rhi_.data() + first,
              alo_.data() + first, aspan_.data() + first, pass_.data(), last - first, a, b, rlo, rhi, q_full, qlo,
              qspan, turn);
  }
  S3D_LOOP_BODY static void scan_loop(const double* __restrict lo, const double* __restrict hi, const double* __restrict r0,
                        const double* __restrict r1, const double* __restrict alo, const double* __restrict aspan,
                        double* __restrict pass, std::size_t n, double a, double b, double rlo, double rhi,
                        double q_full, double qlo, double qspan, double turn) {
    constexpr double two_pi = 2.0 * std::numbers::pi;
    for (std::size_t i = 0; i < n; ++i) {
      // Angular: the moving arc [alo, alo + aspan + turn] meets the settled [qlo, qlo + qspan].
      double ahead = qlo - alo[i];
      ahead += ahead < 0.0 ? two_pi : 0.0;
      double behind = alo[i] - qlo;
      behind += behind < 0.0 ? two_pi : 0.0;
      const double angular = std::max(std::max(q_full, ahead <= aspan[i] + turn ? 1.0 : 0.0), behind <= qspan ? 1.0 : 0.0);
      const double axial = (lo[i] <= b ? 1.0 : 0.0) * (hi[i] >= a ? 1.0 : 0.0);
      const double radial = (r0[i] <= rhi ? 1.0 : 0.0) * (r1[i] >= rlo ? 1.0 : 0.0);
      pass[i] = angular * axial * radial;
    }
  }

#define S3D_SCAN_PARAMS                                                                                          \
  const double *__restrict lo, const double *__restrict hi, const double *__restrict r0,                       \
      const double *__restrict r1, const double *__restrict alo, const double *__restrict aspan,               \
      double *__restrict pass, std::size_t n, double a, double b, double rlo, double rhi, double q_full, double qlo, \
      double qspan, double turn
#define S3D_SCAN_ARGS lo, hi, r0, r1, alo, aspan, pass, n, a, b, rlo, rhi, q_full, qlo, qspan, turn
  S3D_ISA_BASELINE static void scan_baseline(S3D_SCAN_PARAMS) { scan_loop(S3D_SCAN_ARGS); }
  S3D_TARGET_AVX2 static void scan_avx2(S3D_SCAN_PARAMS) { scan_loop(S3D_SCAN_ARGS); }
  S3D_TARGET_AVX512 static void scan_avx512(S3D_SCAN_PARAMS) { scan_loop(S3D_SCAN_ARGS); }
#undef S3D_SCAN_PARAMS
#undef S3D_SCAN_ARGS

  // Into [0, 2 pi), for angles within a couple of turns of it (atan2 values and arc ends near
  // them): a few conditional adds instead of fmod.
  static double wrapped(double angle) {
    constexpr double two_pi = 2.0 * std::numbers::pi;
    while (angle < 0.0) angle += two_pi;
    while (angle >= two_pi) angle -= two_pi;
    return angle;
  }
  std::size_t bucket(double z) const {
    const double x = std::floor((z - zmin_) * inv_width_);
    // Clamped to [0, buckets - 1] (NaN to 0) by selects, not branches.
    return static_cast<std::size_t>(x > 0.0 ? std::min(x, double(buckets_ - 1)) : 0.0);
  }

  // What add() collected, one record an item (one append instead of seven); build() sorts it
  // into the arrays the scan reads.
  struct Staged {
    double lo, hi, rlo, rhi, alo, aspan;
    std::uint32_t item, bucket;
  };
  std::vector<Staged> staged_;
  std::vector<double> lo_, hi_, rlo_, rhi_, alo_, aspan_;
  std::vector<std::uint32_t> item_;
  std::vector<std::size_t> start_;  // bucket b holds entries [start_[b], start_[b + 1])
  std::vector<double> pass_;
  std::vector<std::uint32_t> hits_;  // scratch of visit()
  static constexpr std::size_t kBlock = 8;  // entries scanned and listed at a time
  std::size_t count_ = 0;                   // entries (the arrays hold kBlock - 1 of padding more)
  std::vector<std::size_t> fill_;  // scratch of build()
  std::size_t buckets_ = 1;
  double zmin_ = 0.0, inv_width_ = 0.0, reach_ = 0.0;
  kern::Isa isa_ = kern::Isa::baseline;
};

inline void AxialIndex::build() {
  const std::size_t n = staged_.size();
  double longest = 0.0, zmax = -std::numeric_limits<double>::infinity();
  zmin_ = std::numeric_limits<double>::infinity();
  double largest = 0.0;
  for (const Staged& e : staged_) {
    longest = std::max(longest, e.hi - e.lo);
    zmin_ = std::min(zmin_, e.lo);
    zmax = std::max(zmax, e.lo);
    largest = std::max(largest, std::fabs(e.lo));
  }
  // An item with hi >= a has lo >= a - (hi - lo); the rounding of a - longest can exceed that by
  // an ulp of the coordinates, so the scan starts a little lower (the tests decide).
  reach_ = longest + kAxialReachSlackRel * (largest + longest);
  buckets_ = std::clamp<std::size_t>(n / 2, 1, 4096);
  const double span = n > 0 ? zmax - zmin_ : 0.0;
  inv_width_ = span > 0.0 ? double(buckets_) / span : 0.0;
  // Counting sort by bucket, stable (insertion order within a bucket). The vectors only ever grow
  // past their largest size, so a sweep allocates nothing once warm.
  if (start_.size() < buckets_ + 1) start_.resize(buckets_ + 1);
  if (fill_.size() < buckets_) fill_.resize(buckets_);
  std::fill(start_.begin(), start_.begin() + buckets_ + 1, 0);
  for (Staged& e : staged_) {
    e.bucket = static_cast<std::uint32_t>(bucket(e.lo));
    ++start_[e.bucket + 1];
  }
  for (std::size_t b = 0; b < buckets_; ++b) start_[b + 1] += start_[b];
  std::copy(start_.begin(), start_.begin() + buckets_, fill_.begin());
  // Padding past the last entry for the block-wise scan: above every query (lo = +inf), so
  // it fails the axial test.
  count_ = n;
  const std::size_t padded = n + kBlock - 1;
  for (auto* v : {&lo_, &hi_, &rlo_, &rhi_, &alo_, &aspan_}) v->resize(padded);
  item_.resize(padded);
  constexpr double inf = std::numeric_limits<double>::infinity();
  std::fill(lo_.begin() + n, lo_.end(), inf);
  std::fill(rlo_.begin() + n, rlo_.end(), inf);
  std::fill(hi_.begin() + n, hi_.end(), -inf);
  std::fill(rhi_.begin() + n, rhi_.end(), -inf);
  std::fill(alo_.begin() + n, alo_.end(), 0.0);
  std::fill(aspan_.begin() + n, aspan_.end(), 0.0);
  for (const Staged& e : staged_) {
    const std::size_t j = fill_[e.bucket]++;
    lo_[j] = e.lo;
    hi_[j] = e.hi;
    rlo_[j] = e.rlo;
    rhi_[j] = e.rhi;
    alo_[j] = e.alo;
    aspan_[j] = e.aspan;
    item_[j] = e.item;
  }
}

}  // namespace s3d

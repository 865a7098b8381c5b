// Items sorted by an interval along one axis, so that a query finds the items whose interval
// meets the query interval with two binary searches and a short scan. The rotation sweep indexes
// the moving grain's leading features along the rotation axis: a settled feature can only meet
// moving features that share its axial range (every point keeps its axial coordinate while it
// turns).
//
// Sorted by the interval's low end; an item meets [a, b] only if lo <= b and hi >= a, and since
// no interval is longer than the longest one, lo >= a - longest. The scan covers exactly the
// items with lo in [a - longest, b]: no bins, no duplicates to skip.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace s3d {

class AxialIndex {
 public:
  void clear() {
    lo_.clear();
    hi_.clear();
    item_.clear();
    longest_ = 0.0;
    reach_ = 0.0;
  }
  void add(std::uint32_t item, double lo, double hi) {
    lo_.push_back(lo);
    hi_.push_back(hi);
    item_.push_back(item);
    longest_ = std::max(longest_, hi - lo);
  }
  // Call once after the last add(). Ties in lo are ordered by item (items are unique), so the
  // visiting order is the same in every run.
  void sort() {
    entries_.resize(lo_.size());
    for (std::size_t i = 0; i < lo_.size(); ++i) entries_[i] = {lo_[i], hi_[i], item_[i]};
    std::sort(entries_.begin(), entries_.end(),
              [](const Entry& a, const Entry& b) { return a.lo < b.lo || (a.lo == b.lo && a.item < b.item); });
    for (std::size_t i = 0; i < entries_.size(); ++i) {
      lo_[i] = entries_[i].lo;
      hi_[i] = entries_[i].hi;
      item_[i] = entries_[i].item;
    }
    // An item with hi >= a has lo >= a - (hi - lo); the rounding of a - longest can exceed that
    // by an ulp of the coordinates, so the search starts a little lower (hi >= a decides).
    double largest = 0.0;
    for (double v : lo_) largest = std::max(largest, std::fabs(v));
    reach_ = longest_ + 1e-12 * (largest + longest_);
  }
  std::size_t size() const { return lo_.size(); }

  // Calls f(item) once for each item whose interval meets [a, b], in ascending lo.
  template <class F>
  void visit(double a, double b, F&& f) const {
    const auto first = std::lower_bound(lo_.begin(), lo_.end(), a - reach_);
    const auto last = std::upper_bound(first, lo_.end(), b);
    for (auto i = static_cast<std::size_t>(first - lo_.begin()), end = static_cast<std::size_t>(last - lo_.begin());
         i < end; ++i)
      if (hi_[i] >= a) f(item_[i]);
  }

 private:
  struct Entry {
    double lo, hi;
    std::uint32_t item;
  };
  std::vector<double> lo_, hi_;
  std::vector<std::uint32_t> item_;
  std::vector<Entry> entries_;
  double longest_ = 0.0, reach_ = 0.0;
};

}  // namespace s3d

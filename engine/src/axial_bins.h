// Items binned by an interval along one axis, so that a query visits only the items whose
// interval can meet the query interval. The rotation sweep bins the moving grain's leading
// features along the rotation axis: a settled feature can only meet moving features that share
// its axial range (every point keeps its axial coordinate while turning).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace s3d {

class AxialBins {
 public:
  // Bins spanning [lo, hi]; intervals outside are clamped into the end bins.
  void reset(double lo, double hi, std::size_t items) {
    bins_ = static_cast<int>(std::clamp<std::size_t>(items / 4, 1, 4096));
    lo_ = lo;
    const double span = hi - lo;
    inv_width_ = span > 0.0 ? bins_ / span : 0.0;
    if (bin_.size() < static_cast<std::size_t>(bins_)) bin_.resize(bins_);
    for (int b = 0; b < bins_; ++b) bin_[b].clear();
    seen_.assign(items, 0);
    epoch_ = 0;
    spanning_ = false;
  }
  void add(std::uint32_t item, double zlo, double zhi) {
    const int b0 = index(zlo), b1 = index(zhi);
    spanning_ |= b1 > b0;
    for (int b = b0; b <= b1; ++b) bin_[b].push_back(item);
  }
  // Calls f(item) once for each item in a bin that the interval [lo, hi] meets, in bin order.
  template <class F>
  void visit(double lo, double hi, F&& f) {
    const int b0 = index(lo), b1 = index(hi);
    if (!spanning_) {  // every item in one bin: no duplicates to skip
      for (int b = b0; b <= b1; ++b)
        for (std::uint32_t item : bin_[b]) f(item);
      return;
    }
    ++epoch_;
    for (int b = b0; b <= b1; ++b)
      for (std::uint32_t item : bin_[b])
        if (seen_[item] != epoch_) {
          seen_[item] = epoch_;
          f(item);
        }
  }

 private:
  int index(double z) const {
    const double x = std::floor((z - lo_) * inv_width_);
    return static_cast<int>(std::clamp(x, 0.0, double(bins_ - 1)));
  }

  double lo_ = 0.0, inv_width_ = 0.0;
  int bins_ = 1;
  std::vector<std::vector<std::uint32_t>> bin_;
  std::vector<std::uint32_t> seen_;
  std::uint32_t epoch_ = 0;
  bool spanning_ = false;
};

}  // namespace s3d

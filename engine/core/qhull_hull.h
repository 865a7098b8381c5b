// One run of Qhull's 3-D convex hull ("qhull Qt": triangulated facets), its set-up and clean-up
// in one place for the grain shapes (grains/convex_hull.cpp) and the shape descriptors
// (analysis/grain_shape.cpp). Qhull's reentrant library keeps its state in the object, so hulls
// can be made in parallel; its messages go to a null stream (the callers report a failure in
// their own words). Header-only: only files of libraries that link Qhull::qhull_r include it.
#pragma once

#include <cstdio>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace s3d {

class QhullHull {
 public:
  // points: x, y, z of n points, interleaved; they must outlive the object (Qhull keeps them).
  QhullHull(double* points, int n) {
    // Qhull reports its errors on this stream; the callers only need to know that it failed.
    static thread_local std::FILE* const null_sink = std::fopen("/dev/null", "w");
    std::FILE* const sink = null_sink ? null_sink : stderr;
    qhT* qh = &state_;
    QHULL_LIB_CHECK
    qh_zero(qh, sink);
    char options[] = "qhull Qt";
    exit_code_ = qh_new_qhull(qh, 3, n, points, False, options, nullptr, sink);
  }
  ~QhullHull() {
    qh_freeqhull(&state_, !qh_ALL);
    int curlong = 0, totlong = 0;
    qh_memfreeshort(&state_, &curlong, &totlong);
  }
  QhullHull(const QhullHull&) = delete;
  QhullHull& operator=(const QhullHull&) = delete;

  bool ok() const { return exit_code_ == 0; }
  int exit_code() const { return exit_code_; }
  qhT* qh() { return &state_; }  // for Qhull's FORALL... macros, which name it `qh`

 private:
  qhT state_;
  int exit_code_ = -1;
};

}  // namespace s3d

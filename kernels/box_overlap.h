// Which of n axis-aligned boxes (structure-of-arrays) overlap a query box: the contact finder's
// inner loop, one settled triangle's box against the moving grain's triangles near it. Closed
// intervals, as Aabb::overlaps; out[i] = 1 or 0. Vectorised, compiled per instruction set.
#pragma once

#include <cstddef>

#include "kernels/simd_isa.h"

namespace s3d::kern {

struct BoxColumns {
  const double *lo_x, *lo_y, *lo_z, *hi_x, *hi_y, *hi_z;
};

namespace detail {

S3D_LOOP_BODY void box_overlap_loop(const double* __restrict lx, const double* __restrict ly,
                                    const double* __restrict lz, const double* __restrict hx,
                                    const double* __restrict hy, const double* __restrict hz, std::size_t n,
                                    double qlx, double qly, double qlz, double qhx, double qhy, double qhz,
                                    double* __restrict out) {
  for (std::size_t i = 0; i < n; ++i)
    out[i] = ((lx[i] <= qhx) & (qlx <= hx[i]) & (ly[i] <= qhy) & (qly <= hy[i]) & (lz[i] <= qhz) & (qlz <= hz[i]))
                 ? 1.0
                 : 0.0;
}
S3D_ISA_BASELINE inline void box_overlap_baseline(const double* __restrict lx, const double* __restrict ly,
                                 const double* __restrict lz, const double* __restrict hx,
                                 const double* __restrict hy, const double* __restrict hz, std::size_t n, double qlx,
                                 double qly, double qlz, double qhx, double qhy, double qhz, double* __restrict out) {
  box_overlap_loop(lx, ly, lz, hx, hy, hz, n, qlx, qly, qlz, qhx, qhy, qhz, out);
}
S3D_TARGET_AVX2 inline void box_overlap_avx2(const double* __restrict lx, const double* __restrict ly,
                                             const double* __restrict lz, const double* __restrict hx,
                                             const double* __restrict hy, const double* __restrict hz, std::size_t n,
                                             double qlx, double qly, double qlz, double qhx, double qhy, double qhz,
                                             double* __restrict out) {
  box_overlap_loop(lx, ly, lz, hx, hy, hz, n, qlx, qly, qlz, qhx, qhy, qhz, out);
}
S3D_TARGET_AVX512 inline void box_overlap_avx512(const double* __restrict lx, const double* __restrict ly,
                                                 const double* __restrict lz, const double* __restrict hx,
                                                 const double* __restrict hy, const double* __restrict hz,
                                                 std::size_t n, double qlx, double qly, double qlz, double qhx,
                                                 double qhy, double qhz, double* __restrict out) {
  box_overlap_loop(lx, ly, lz, hx, hy, hz, n, qlx, qly, qlz, qhx, qhy, qhz, out);
}

}  // namespace detail

// The query box is (lo, hi) as three coordinates each.
inline void boxes_overlapping(const BoxColumns& boxes, std::size_t n, const double lo[3], const double hi[3], double* out,
                              Isa isa = Isa::baseline) {
  isa_pick(isa, detail::box_overlap_baseline, detail::box_overlap_avx2, detail::box_overlap_avx512)(
      boxes.lo_x, boxes.lo_y, boxes.lo_z, boxes.hi_x, boxes.hi_y, boxes.hi_z, n, lo[0], lo[1], lo[2], hi[0], hi[1],
      hi[2], out);
}

}  // namespace s3d::kern

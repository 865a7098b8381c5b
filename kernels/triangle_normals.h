// Outward unit normals of a mesh's triangles, batched: the falling grain's normals after every
// turn (a cross product, a square root and a division per face, which the scalar loop spends its
// time waiting on). The loop is written once over flat arrays and compiled for the baseline, AVX2
// and AVX-512 (simd_isa.h); every lane does what normalized(cross(b - a, c - a)) does, operation for
// operation, so the normals are the scalar ones to the last bit.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "simd_isa.h"
#include "vec3.h"

namespace s3d::kern {

namespace triangle_normals_detail {

// points: x, y, z interleaved; corners: three point indices per triangle; normals out as
// x, y, z columns.
S3D_LOOP_BODY void loop(const double* __restrict points, const std::uint32_t* __restrict corners,
                        double* __restrict nx, double* __restrict ny, double* __restrict nz, std::size_t n) {
  for (std::size_t t = 0; t < n; ++t) {
    const std::size_t a = 3 * std::size_t{corners[3 * t]}, b = 3 * std::size_t{corners[3 * t + 1]},
                      c = 3 * std::size_t{corners[3 * t + 2]};
    const double ux = points[b] - points[a], uy = points[b + 1] - points[a + 1], uz = points[b + 2] - points[a + 2];
    const double vx = points[c] - points[a], vy = points[c + 1] - points[a + 1], vz = points[c + 2] - points[a + 2];
    const double x = uy * vz - uz * vy, y = uz * vx - ux * vz, z = ux * vy - uy * vx;
    const double len = std::sqrt(x * x + y * y + z * z);
    const bool ok = len > 0.0;
    const double s = 1.0 / len;
    nx[t] = ok ? s * x : 0.0;
    ny[t] = ok ? s * y : 0.0;
    nz[t] = ok ? s * z : 0.0;
  }
}

S3D_ISA_BASELINE inline void baseline(const double* points, const std::uint32_t* corners, double* nx, double* ny, double* nz,
                     std::size_t n) {
  loop(points, corners, nx, ny, nz, n);
}
S3D_TARGET_AVX2 inline void avx2(const double* points, const std::uint32_t* corners, double* nx, double* ny,
                                 double* nz, std::size_t n) {
  loop(points, corners, nx, ny, nz, n);
}
S3D_TARGET_AVX512 inline void avx512(const double* points, const std::uint32_t* corners, double* nx, double* ny,
                                     double* nz, std::size_t n) {
  loop(points, corners, nx, ny, nz, n);
}

}  // namespace triangle_normals_detail

// normals[t] = normalized(cross(p[b] - p[a], p[c] - p[a])) for triangle t = (a, b, c), zero for a
// degenerate one; nx, ny, nz are scratch of n doubles each.
inline void triangle_normals(const Vec3* points, const std::uint32_t* corners, std::size_t n, double* nx, double* ny,
                             double* nz, Vec3* normals, Isa isa) {
  const double* p = &points[0].x;
  isa_pick(isa, triangle_normals_detail::baseline, triangle_normals_detail::avx2, triangle_normals_detail::avx512)(p, corners, nx, ny, nz, n);
  for (std::size_t t = 0; t < n; ++t) normals[t] = {nx[t], ny[t], nz[t]};
}

}  // namespace s3d::kern

// The instruction set the batched loops run on, chosen once per run (as Embree chooses its ISA
// once). Each vectorised loop body is written once, as an always-inline function, and compiled
// twice: for the x86-64 baseline (SSE2, two doubles a lane group) and for AVX2 (four), behind a
// run-time dispatch. Both give the same bits: the loops use IEEE operations only (+ - * / sqrt,
// comparisons, selects), and with -ffp-contract=off no multiply-add is fused.
#pragma once

namespace s3d::kern {

enum class Isa { baseline, avx2 };

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define S3D_HAVE_AVX2_DISPATCH 1
#define S3D_TARGET_AVX2 __attribute__((target("avx2")))
#define S3D_LOOP_BODY inline __attribute__((always_inline))
inline bool cpu_has_avx2() { return __builtin_cpu_supports("avx2"); }
#else
#define S3D_HAVE_AVX2_DISPATCH 0
#define S3D_TARGET_AVX2
#define S3D_LOOP_BODY inline
inline bool cpu_has_avx2() { return false; }
#endif

// The widest instruction set this CPU runs.
inline Isa best_isa() { return cpu_has_avx2() ? Isa::avx2 : Isa::baseline; }

}  // namespace s3d::kern

// The instruction set the batched loops run on, chosen once per run (as Embree chooses its ISA
// once). Each vectorised loop body is written once, as an always-inline function, and compiled
// three times: for the x86-64 baseline (SSE2, two doubles a lane group), for AVX2 (four) and for
// AVX-512 (eight, with 32 registers, so the long filters of rotation_batch.h spill less), behind a
// run-time dispatch (isa_pick). All give the same bits: the loops use IEEE operations only
// (+ - * / sqrt, comparisons, selects), and with -ffp-contract=off no multiply-add is fused.
#pragma once

namespace s3d::kern {

enum class Isa { baseline, avx2, avx512 };

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
// Each compiled twin is a function of its own that GCC neither inlines into its caller nor
// specialises for the caller's arguments (noipa), so each loop is compiled in one context only,
// the same whoever calls it. GCC 12 failed with an internal compiler error
// (gimple_expand_vec_cond_expr) on an AVX-512 filter whose baseline twin was inlined into the
// same caller. The twins run once per block of lanes: a call is nothing against the loop.
// Clang (the sanitizer and fuzz build) has no noipa; noinline keeps the twins apart there.
#if defined(__clang__)
#define S3D_NOIPA noinline
#else
#define S3D_NOIPA noipa
#endif
#define S3D_ISA_BASELINE __attribute__((S3D_NOIPA))
#define S3D_TARGET_AVX2 __attribute__((target("avx2"), S3D_NOIPA))
#define S3D_TARGET_AVX512 __attribute__((target("avx512f,avx512dq,avx512vl"), S3D_NOIPA))
#define S3D_LOOP_BODY inline __attribute__((always_inline))
inline bool cpu_has_avx2() { return __builtin_cpu_supports("avx2"); }
inline bool cpu_has_avx512() {
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl");
}
#else
#define S3D_ISA_BASELINE
#define S3D_TARGET_AVX2
#define S3D_TARGET_AVX512
#define S3D_LOOP_BODY inline
inline bool cpu_has_avx2() { return false; }
inline bool cpu_has_avx512() { return false; }
#endif

inline bool cpu_has(Isa isa) {
  return isa == Isa::baseline || (isa == Isa::avx2 && cpu_has_avx2()) || (isa == Isa::avx512 && cpu_has_avx512());
}

// Every instruction set a loop is compiled for, narrowest first.
inline constexpr Isa kAllIsas[] = {Isa::baseline, Isa::avx2, Isa::avx512};

// The widest instruction set this CPU runs.
inline Isa best_isa() { return cpu_has_avx512() ? Isa::avx512 : cpu_has_avx2() ? Isa::avx2 : Isa::baseline; }

inline const char* isa_name(Isa isa) {
  return isa == Isa::avx512 ? "avx512" : isa == Isa::avx2 ? "avx2" : "sse2 (baseline)";
}

// The compiled twin of a loop for `isa`.
template <class Loop>
inline Loop isa_pick(Isa isa, Loop baseline, Loop avx2, Loop avx512) {
  return isa == Isa::avx512 ? avx512 : isa == Isa::avx2 ? avx2 : baseline;
}

}  // namespace s3d::kern

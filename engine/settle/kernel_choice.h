// What a KernelVariant (settle3d/kernel_variant.h) means for the stages that run kernels: batched or
// scalar, and for the batched ones the instruction set of their vectorised loops.
#pragma once

#include "kernels/simd_isa.h"
#include "settle3d/kernel_variant.h"

namespace s3d {

inline bool is_batched(KernelVariant v) { return v != KernelVariant::reference; }

inline kern::Isa isa_of(KernelVariant v) {
  switch (v) {
    case KernelVariant::batched: return kern::best_isa();
    case KernelVariant::batched_avx2: return kern::Isa::avx2;
    case KernelVariant::batched_avx512: return kern::Isa::avx512;
    default: return kern::Isa::baseline;
  }
}

}  // namespace s3d

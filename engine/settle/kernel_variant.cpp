#include "settle3d/kernel_variant.h"

#include "kernel_choice.h"

namespace s3d {

const char* kernel_variant_name(KernelVariant v) {
  switch (v) {
    case KernelVariant::batched: return "batched";
    case KernelVariant::batched_sse2: return "batched-sse2";
    case KernelVariant::batched_avx2: return "batched-avx2";
    case KernelVariant::batched_avx512: return "batched-avx512";
    case KernelVariant::reference: return "reference";
  }
  return "?";
}

std::optional<KernelVariant> kernel_variant_named(const std::string& name) {
  for (const KernelVariant v : {KernelVariant::batched, KernelVariant::batched_sse2, KernelVariant::batched_avx2,
                                KernelVariant::batched_avx512, KernelVariant::reference})
    if (name == kernel_variant_name(v)) return v;
  return std::nullopt;
}

bool kernel_variant_supported(KernelVariant v) { return !is_batched(v) || kern::cpu_has(isa_of(v)); }

}  // namespace s3d

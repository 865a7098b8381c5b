// Which form of the contact kernels a run uses (docs/performance.md): the batched kernels over
// fixed-width blocks of feature pairs, vectorised for the widest instruction set the CPU has
// (the default, fastest) or for a chosen one, or the scalar reference kernels one pair at a time.
// Every variant gives the same pack, byte for byte; they differ only in speed. A header of its
// own: the settling stages that pick their kernels by it need nothing else of the run's API.
#pragma once

#include <optional>
#include <string>

namespace s3d {

enum class KernelVariant { batched, batched_sse2, batched_avx2, batched_avx512, reference };

// The variant's name on the command line ("batched", "batched-sse2", "batched-avx2",
// "batched-avx512", "reference"), and whether this CPU can run it.
const char* kernel_variant_name(KernelVariant v);
bool kernel_variant_supported(KernelVariant v);
// The variant of that name, or nothing for a name no variant has.
std::optional<KernelVariant> kernel_variant_named(const std::string& name);

}  // namespace s3d

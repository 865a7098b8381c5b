// Deterministic random numbers. std::mt19937_64 is specified bit for bit by the standard, but the
// standard distributions are not (their output differs between library versions), so raw bits are
// turned into numbers here. Each grain draws from its own stream, seeded from (run seed, grain
// index): what grain k gets never depends on how many numbers other grains consumed, which keeps
// runs reproducible whatever the thread count or the pathway of earlier grains.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace s3d {

// SplitMix64 finaliser: decorrelates nearby seeds (seed, seed + 1, ...).
constexpr std::uint64_t mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(mix64(seed)) {}
  Rng(std::uint64_t seed, std::uint64_t stream) : engine_(mix64(mix64(seed) ^ mix64(~stream))) {}

  std::uint64_t bits() { return engine_(); }
  // Uniform in [0, 1): the top 53 bits as a dyadic fraction (exact, no rounding).
  double uniform01() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform01(); }

 private:
  std::mt19937_64 engine_;
};

}  // namespace s3d

#pragma once
// Seeded generators with a fixed algorithm, so a seed gives the same numbers with any standard
// library (std::uniform_real_distribution is implementation-defined).

#include <cstdint>

namespace ddc::ddcnet {

/// SplitMix64 (Steele, Lea, Flood 2014): small, fast, good enough for initialization and noise.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}

  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1) with 53 random bits.
  double uniform01() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform01(); }
  /// Uniform integer in [0, n), n ≥ 1 (modulo bias < n / 2^64, irrelevant for our n).
  std::uint64_t below(std::uint64_t n) { return next() % n; }

 private:
  std::uint64_t state_;
};

}  // namespace ddc::ddcnet

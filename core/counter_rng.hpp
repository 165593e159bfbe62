#pragma once
// Random numbers addressed by a key instead of drawn from a sequence: the value for (seed,
// stream, a, b, c) is a hash of those integers, so results do not depend on the order in which
// threads reach them. A seed therefore gives byte-identical output at any thread count.
#include <cmath>
#include <cstdint>
#include <numbers>

namespace umbra {

class CounterRng {
 public:
  explicit constexpr CounterRng(std::uint64_t seed) : seed_(mix(seed ^ 0x5851F42D4C957F2Dull)) {}

  // 64 random bits for the key (stream, a, b, c).
  constexpr std::uint64_t bits(std::uint64_t stream, std::uint64_t a, std::uint64_t b = 0,
                               std::uint64_t c = 0) const {
    std::uint64_t h = mix(seed_ ^ stream);
    h = mix(h ^ a);
    h = mix(h ^ (b + 0x9E3779B97F4A7C15ull));
    return mix(h ^ (c + 0xD1B54A32D192ED03ull));
  }
  // Uniform in [0, 1) with 53 random bits.
  double uniform(std::uint64_t stream, std::uint64_t a, std::uint64_t b = 0,
                 std::uint64_t c = 0) const {
    return static_cast<double>(bits(stream, a, b, c) >> 11) * 0x1.0p-53;
  }
  // Standard normal (Box-Muller on two keyed uniforms).
  double normal(std::uint64_t stream, std::uint64_t a, std::uint64_t b = 0,
                std::uint64_t c = 0) const {
    const double u1 = 1.0 - uniform(stream, a, b, 2 * c);  // (0, 1]: log is finite
    const double u2 = uniform(stream, a, b, 2 * c + 1);
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }

 private:
  // SplitMix64's finaliser (Steele, Lea & Flood 2014): a bijection with full avalanche.
  static constexpr std::uint64_t mix(std::uint64_t z) {
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  std::uint64_t seed_;
};

}  // namespace umbra

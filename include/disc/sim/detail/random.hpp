// Seeded randomness of the synthetic scenes: a portable host generator (the same sequence with
// every standard library) and a counter-based hash for per-pixel noise on both backends.
#pragma once

#include <disc/core/config.hpp>

#include <cstdint>

namespace disc::sim::detail {

/// splitmix64's finaliser: a bijective 64-bit mix, identical on host and device.
DISC_HD constexpr std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

/// A counter-based hash of (seed, a, b, c): independent streams per frame, pixel and purpose.
DISC_HD constexpr std::uint64_t hash4(std::uint64_t seed, std::uint64_t a, std::uint64_t b,
                                      std::uint64_t c) {
  std::uint64_t h = mix64(seed + 0x9e3779b97f4a7c15ull);
  h = mix64(h ^ (a + 0x632be59bd9b4e019ull));
  h = mix64(h ^ (b + 0x85ebca77c2b2ae63ull));
  return mix64(h ^ (c + 0x27d4eb2f165667c5ull));
}

/// The top 24 bits of a hash as a float in [0, 1) (exact: a multiple of 2^-24).
DISC_HD constexpr float unit_float(std::uint64_t h) {
  return static_cast<float>(h >> 40) * (1.0f / 16777216.0f);
}

/// Approximately standard normal: four 16-bit uniforms summed exactly in integers, scaled by the
/// sum's standard deviation 65536 / sqrt(3) (one correctly rounded product on both backends).
DISC_HD inline float irwin_hall4(std::uint64_t h) {
  const auto s = static_cast<std::int32_t>((h & 0xffff) + ((h >> 16) & 0xffff)
                                           + ((h >> 32) & 0xffff) + (h >> 48));
#if defined(__CUDA_ARCH__)
  return __fmul_rn(static_cast<float>(s - 131070), 1.0f / 37837.23f);
#else
  return static_cast<float>(s - 131070) * (1.0f / 37837.23f);
#endif
}

/// A small sequential generator (splitmix64) for host-side scene and trajectory generation.
class rng {
 public:
  explicit rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    state_ += 0x9e3779b97f4a7c15ull;
    return mix64(state_);
  }
  /// Uniform in [a, b).
  float uniform(float a, float b) { return a + (b - a) * unit_float(next()); }
  /// Uniform integer in [0, n), n > 0.
  std::uint32_t below(std::uint32_t n) {
    return static_cast<std::uint32_t>((next() >> 32) * n >> 32);
  }
  /// True with probability p.
  bool chance(float p) { return unit_float(next()) < p; }

 private:
  std::uint64_t state_;
};

}  // namespace disc::sim::detail

// 63-bit Morton codes (21 bits per axis) and the bit helpers of the radix-tree build.
#pragma once

#include <disc/spatial/aabb.hpp>

#include <bit>
#include <cstdint>

namespace disc::detail {

/// Spreads the low 21 bits of `v` so that bit k moves to bit 3k.
DISC_HD constexpr std::uint64_t spread_bits_21(std::uint64_t v) noexcept {
  v &= 0x1fffffull;
  v = (v | v << 32) & 0x1f00000000ffffull;
  v = (v | v << 16) & 0x1f0000ff0000ffull;
  v = (v | v << 8) & 0x100f00f00f00f00full;
  v = (v | v << 4) & 0x10c30c30c30c30c3ull;
  v = (v | v << 2) & 0x1249249249249249ull;
  return v;
}

/// One coordinate quantised to 21 bits: 0 at `lo`, 2^21 - 1 at `lo + 1 / inv_extent`.
/// `inv_extent` is 0 on an axis where the scene is flat, which maps every value to 0.
template <class T>
DISC_HD constexpr std::uint64_t quantise_21(T v, T lo, T inv_extent) noexcept {
  constexpr T cells = T(1u << 21);
  const T scaled = (v - lo) * inv_extent * cells;
  if (!(scaled > T(0))) return 0;  // also maps NaN to 0
  if (scaled >= cells - T(1)) return (1u << 21) - 1;
  return static_cast<std::uint64_t>(scaled);
}

/// The 63-bit Morton code of point `p` in a scene starting at `lo` with per-axis reciprocal
/// extents `inv` (x in the most significant position of each bit triple).
template <class T>
DISC_HD constexpr std::uint64_t morton63(const vec3<T>& p, const vec3<T>& lo,
                                         const vec3<T>& inv) noexcept {
  return spread_bits_21(quantise_21(p.x, lo.x, inv.x)) << 2
         | spread_bits_21(quantise_21(p.y, lo.y, inv.y)) << 1
         | spread_bits_21(quantise_21(p.z, lo.z, inv.z));
}

/// The position of the highest set bit of a non-zero value.
DISC_HD inline int highest_bit(std::uint64_t v) noexcept {
#if defined(__CUDA_ARCH__)
  return 63 - __clzll(static_cast<long long>(v));
#else
  return 63 - std::countl_zero(v);
#endif
}

/// Karras' node-split key between sorted leaves i and i + 1: the highest bit in which their
/// augmented keys (Morton code, then leaf index) differ. Codes that differ give 32..94 and equal
/// codes fall back on the indices (0..31), so every value is distinct along any root-to-leaf
/// path and the tree over n < 2^31 leaves has at most 95 internal levels.
DISC_HD inline int split_key(const std::uint64_t* codes, std::uint32_t i) noexcept {
  const std::uint64_t x = codes[i] ^ codes[i + 1];
  return x != 0 ? 32 + highest_bit(x) : highest_bit(std::uint64_t{i} ^ (std::uint64_t{i} + 1));
}

}  // namespace disc::detail

// disc::half: 16-bit IEEE storage for feature vectors, and the scalar traits feature code uses.
//
// Under nvcc `disc::half` is CUDA's `__half`, so device code and cuBLAS see the native type. A
// host-only g++ build has no `__half`, so there it is a 16-bit storage struct with exact
// round-to-nearest-even conversions. Either way arithmetic happens in float: features are loaded
// with `to_float`, combined in float and stored with `from_float<T>`.
#pragma once

#include <disc/core/config.hpp>

#include <bit>
#include <concepts>
#include <cstdint>
#include <type_traits>

#if DISC_HAS_CUDA
#include <cuda_fp16.h>
#endif

namespace disc {

#if DISC_HAS_CUDA
/// 16-bit IEEE binary16 storage (CUDA's `__half` under nvcc).
using half = __half;
#else
/// 16-bit IEEE binary16 storage; convert with `to_float` and `from_float<half>`.
struct half {
  std::uint16_t bits;
};
#endif

static_assert(sizeof(half) == 2 && std::is_trivially_copyable_v<half>);

namespace detail {
// Software conversions for the host build; they agree with CUDA's __float2half_rn and
// __half2float on every non-NaN value.
inline float half_bits_to_float(std::uint16_t h) {
  const std::uint32_t sign = static_cast<std::uint32_t>(h & 0x8000u) << 16;
  std::uint32_t exp = (h >> 10) & 0x1Fu;
  std::uint32_t mant = h & 0x3FFu;
  if (exp == 0x1F) return std::bit_cast<float>(sign | 0x7F800000u | (mant << 13));
  if (exp == 0) {
    if (mant == 0) return std::bit_cast<float>(sign);
    // Subnormal: renormalise into the float exponent range.
    exp = 113;
    while ((mant & 0x400u) == 0) {
      mant <<= 1;
      --exp;
    }
    mant &= 0x3FFu;
    return std::bit_cast<float>(sign | (exp << 23) | (mant << 13));
  }
  return std::bit_cast<float>(sign | ((exp + 112) << 23) | (mant << 13));
}

inline std::uint16_t float_to_half_bits(float f) {
  const std::uint32_t x = std::bit_cast<std::uint32_t>(f);
  const auto sign = static_cast<std::uint16_t>((x >> 16) & 0x8000u);
  const std::uint32_t abs = x & 0x7FFFFFFFu;
  if (abs > 0x7F800000u) return static_cast<std::uint16_t>(sign | 0x7E00u);   // NaN
  if (abs >= 0x477FF000u) return static_cast<std::uint16_t>(sign | 0x7C00u);  // rounds to inf
  if (abs < 0x38800000u) {
    // Subnormal or zero: shift the implicit-one mantissa into place, rounding to nearest even.
    if (abs < 0x33000000u) return sign;
    const std::uint32_t exp = abs >> 23;
    const std::uint32_t mant = (abs & 0x7FFFFFu) | 0x800000u;
    const std::uint32_t shift = 126 - exp;
    std::uint32_t out = mant >> shift;
    const std::uint32_t rest = mant & ((1u << shift) - 1);
    const std::uint32_t halfway = 1u << (shift - 1);
    if (rest > halfway || (rest == halfway && (out & 1u))) ++out;
    return static_cast<std::uint16_t>(sign | out);
  }
  std::uint32_t out = ((abs >> 13) - (112u << 10));
  const std::uint32_t rest = abs & 0x1FFFu;
  if (rest > 0x1000u || (rest == 0x1000u && (out & 1u))) ++out;
  return static_cast<std::uint16_t>(sign | out);
}
}  // namespace detail

/// The element types feature grids, banks and embeddings may hold.
template <class T>
concept feature_scalar = std::same_as<T, float> || std::same_as<T, half>;

/// The value of a feature element as float (exact for both types).
DISC_HD inline float to_float(float x) {
  return x;
}
DISC_HD inline float to_float(half x) {
#if DISC_HAS_CUDA
  return __half2float(x);
#else
  return detail::half_bits_to_float(x.bits);
#endif
}

/// `x` stored as T, rounded to nearest even for half (overflow gives infinity).
template <feature_scalar T>
DISC_HD inline T from_float(float x) {
  if constexpr (std::same_as<T, float>) {
    return x;
  } else {
#if DISC_HAS_CUDA
    return __float2half_rn(x);
#else
    return half{detail::float_to_half_bits(x)};
#endif
  }
}

namespace detail {
/// A feature element (float or half) stored as T, through float: exact widening, rounded
/// narrowing.
template <feature_scalar T>
struct convert_feature {
  template <class U>
  DISC_HD T operator()(U x) const {
    return from_float<T>(to_float(x));
  }
};
}  // namespace detail

}  // namespace disc

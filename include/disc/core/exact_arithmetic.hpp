// Floating-point operations rounded exactly as written, on both backends.
//
// nvcc contracts a * b + c into one fused multiply-add on the device while g++ for x86-64 does
// not, so the same expression can differ in its last bit between disc::host and disc::cuda. Where
// that bit decides a discrete result (the voxel a point falls in, a ray's first hit, a tie between
// nearest neighbours) the code uses these instead, and the two backends agree bit for bit.
#pragma once

#include <disc/core/config.hpp>

#include <cmath>
#include <type_traits>

namespace disc::detail {

template <class T>
concept ieee_real = std::is_same_v<T, float> || std::is_same_v<T, double>;

template <ieee_real T>
DISC_HD inline T mul_rn(T a, T b) noexcept {
#if defined(__CUDA_ARCH__)
  if constexpr (std::is_same_v<T, float>)
    return __fmul_rn(a, b);
  else
    return __dmul_rn(a, b);
#else
  return a * b;
#endif
}

template <ieee_real T>
DISC_HD inline T add_rn(T a, T b) noexcept {
#if defined(__CUDA_ARCH__)
  if constexpr (std::is_same_v<T, float>)
    return __fadd_rn(a, b);
  else
    return __dadd_rn(a, b);
#else
  return a + b;
#endif
}

template <ieee_real T>
DISC_HD inline T sub_rn(T a, T b) noexcept {
#if defined(__CUDA_ARCH__)
  if constexpr (std::is_same_v<T, float>)
    return __fsub_rn(a, b);
  else
    return __dsub_rn(a, b);
#else
  return a - b;
#endif
}

template <ieee_real T>
DISC_HD inline T div_rn(T a, T b) noexcept {
#if defined(__CUDA_ARCH__)
  if constexpr (std::is_same_v<T, float>)
    return __fdiv_rn(a, b);
  else
    return __ddiv_rn(a, b);
#else
  return a / b;
#endif
}

template <ieee_real T>
DISC_HD inline T sqrt_rn(T a) noexcept {
#if defined(__CUDA_ARCH__)
  if constexpr (std::is_same_v<T, float>)
    return __fsqrt_rn(a);
  else
    return __dsqrt_rn(a);
#else
  return std::sqrt(a);
#endif
}

/// a.x b.x + a.y b.y + a.z b.z, summed left to right without contraction.
template <class V>
DISC_HD inline auto dot_rn(const V& a, const V& b) noexcept {
  return add_rn(add_rn(mul_rn(a.x, b.x), mul_rn(a.y, b.y)), mul_rn(a.z, b.z));
}

}  // namespace disc::detail

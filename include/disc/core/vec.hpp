// disc::vec3: a plain 3-vector for bulk arrays of points, normals and box corners.
//
// Eigen is disc's type at API boundaries (poses, intrinsics); arrays that kernels index use this
// trivially copyable aggregate, whose operations are all DISC_HD.
#pragma once

#include <disc/core/config.hpp>

#include <cmath>
#include <type_traits>

namespace disc {

template <class T>
struct vec3 {
  static_assert(std::is_floating_point_v<T> || std::is_integral_v<T>);
  T x{}, y{}, z{};

  DISC_HD constexpr T& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  DISC_HD constexpr const T& operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  friend constexpr bool operator==(const vec3&, const vec3&) = default;
};

using vec3f = vec3<float>;
using vec3d = vec3<double>;

template <class T>
DISC_HD constexpr vec3<T> operator+(vec3<T> a, vec3<T> b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
template <class T>
DISC_HD constexpr vec3<T> operator-(vec3<T> a, vec3<T> b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
template <class T>
DISC_HD constexpr vec3<T> operator*(vec3<T> a, T s) {
  return {a.x * s, a.y * s, a.z * s};
}
template <class T>
DISC_HD constexpr vec3<T> operator*(T s, vec3<T> a) {
  return a * s;
}
template <class T>
DISC_HD constexpr T dot(vec3<T> a, vec3<T> b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
template <class T>
DISC_HD constexpr vec3<T> cross(vec3<T> a, vec3<T> b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <class T>
DISC_HD constexpr T squared_norm(vec3<T> a) {
  return dot(a, a);
}
template <class T>
DISC_HD T norm(vec3<T> a) {
  return std::sqrt(squared_norm(a));
}
/// Component-wise minimum and maximum.
template <class T>
DISC_HD constexpr vec3<T> min(vec3<T> a, vec3<T> b) {
  return {b.x < a.x ? b.x : a.x, b.y < a.y ? b.y : a.y, b.z < a.z ? b.z : a.z};
}
template <class T>
DISC_HD constexpr vec3<T> max(vec3<T> a, vec3<T> b) {
  return {a.x < b.x ? b.x : a.x, a.y < b.y ? b.y : a.y, a.z < b.z ? b.z : a.z};
}
/// True when no component is NaN or infinite.
template <class T>
DISC_HD bool is_finite(vec3<T> a) {
  return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z);
}

}  // namespace disc

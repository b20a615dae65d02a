// disc::aabb: axis-aligned 3-D boxes (float or double) and the geometry the BVH is built on.
//
// Every operation is DISC_HD and constexpr-friendly, so it runs in CUDA kernels and host loops
// alike. Boxes are closed: two boxes that share only a face, an edge or a corner intersect.
#pragma once

#include <disc/core/config.hpp>
#include <disc/core/error.hpp>
#include <disc/core/exact_arithmetic.hpp>
#include <disc/core/vec.hpp>

#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <type_traits>

namespace disc {

/// An axis-aligned box [min, max] (closed on every side). Aggregate:
/// `disc::aabb<float>{{0, 0, 0}, {1, 1, 1}}`. A box is *valid* when its coordinates are finite and
/// min <= max on every axis; a flat (min == max on some axes) or point-like box is valid.
/// `aabb::empty()` (min = +inf, max = -inf) is the identity of `merge` and is not valid.
template <class T>
struct aabb {
  static_assert(std::is_floating_point_v<T>, "disc::aabb holds float or double coordinates");
  using value_type = T;

  vec3<T> min;
  vec3<T> max;

  /// The box containing nothing: merging it with a box b gives b.
  DISC_HD static constexpr aabb empty() noexcept {
    constexpr T inf = std::numeric_limits<T>::infinity();
    return {{inf, inf, inf}, {-inf, -inf, -inf}};
  }
};

namespace detail {
template <class T>
DISC_HD constexpr T min_of(T a, T b) noexcept {
  return b < a ? b : a;
}
template <class T>
DISC_HD constexpr T max_of(T a, T b) noexcept {
  return a < b ? b : a;
}
template <class T>
DISC_HD constexpr bool finite(T v) noexcept {
  // v - v is NaN for NaN and +-inf, 0 otherwise; avoids std::isfinite, which is not constexpr.
  return (v - v) == T(0);
}
// Separation of [lo, hi] from [qlo, qhi] along one axis, 0 when they overlap.
template <class T>
DISC_HD constexpr T gap(T lo, T hi, T qlo, T qhi) noexcept {
  return qhi < lo ? lo - qhi : (hi < qlo ? qlo - hi : T(0));
}
template <class T>
DISC_HD inline T sum_of_squares(T dx, T dy, T dz) noexcept {
  return add_rn(add_rn(mul_rn(dx, dx), mul_rn(dy, dy)), mul_rn(dz, dz));
}
}  // namespace detail

/// True when every coordinate is finite and min <= max on every axis.
template <class T>
DISC_HD constexpr bool is_valid(const aabb<T>& b) noexcept {
  using detail::finite;
  return finite(b.min.x) && finite(b.min.y) && finite(b.min.z) && finite(b.max.x) && finite(b.max.y)
         && finite(b.max.z) && b.min.x <= b.max.x && b.min.y <= b.max.y && b.min.z <= b.max.z;
}

/// True when the box contains no point (min > max on some axis, e.g. `aabb<T>::empty()`).
template <class T>
DISC_HD constexpr bool is_empty(const aabb<T>& b) noexcept {
  return b.max.x < b.min.x || b.max.y < b.min.y || b.max.z < b.min.z;
}

/// The box [min, max]. Throws `disc::error` ("disc::make_aabb: ...") when a coordinate is not
/// finite or min > max on an axis (the message names the axis).
template <class T>
aabb<T> make_aabb(const vec3<T>& min, const vec3<T>& max) {
  const aabb<T> b{min, max};
  for (int a = 0; a < 3; ++a) {
    if (!detail::finite(min[a]) || !detail::finite(max[a])) {
      throw error("disc::make_aabb", "coordinate on axis " + std::to_string(a) + " is not finite");
    }
    if (max[a] < min[a]) {
      throw error("disc::make_aabb", "min > max on axis " + std::to_string(a) + " ("
                                         + std::to_string(min[a]) + " > " + std::to_string(max[a])
                                         + ")");
    }
  }
  return b;
}

/// The box [centre - half, centre + half]. Throws `disc::error` when a value is not finite or a
/// half extent is negative.
template <class T>
aabb<T> make_aabb_centered(const vec3<T>& centre, const vec3<T>& half) {
  for (int a = 0; a < 3; ++a) {
    if (!(half[a] >= T(0))) {
      throw error("disc::make_aabb_centered",
                  "half extent on axis " + std::to_string(a) + " is negative or NaN");
    }
  }
  return make_aabb<T>({centre.x - half.x, centre.y - half.y, centre.z - half.z},
                      {centre.x + half.x, centre.y + half.y, centre.z + half.z});
}

/// The centre of a box (undefined for an empty box).
template <class T>
DISC_HD constexpr vec3<T> centroid(const aabb<T>& b) noexcept {
  return {(b.min.x + b.max.x) * T(0.5), (b.min.y + b.max.y) * T(0.5), (b.min.z + b.max.z) * T(0.5)};
}

/// The smallest box containing `b` and the point `p`.
template <class T>
DISC_HD constexpr aabb<T> expand(const aabb<T>& b, const vec3<T>& p) noexcept {
  using detail::max_of;
  using detail::min_of;
  return {{min_of(b.min.x, p.x), min_of(b.min.y, p.y), min_of(b.min.z, p.z)},
          {max_of(b.max.x, p.x), max_of(b.max.y, p.y), max_of(b.max.z, p.z)}};
}

/// The smallest box containing `a` and `b` (either may be empty).
template <class T>
DISC_HD constexpr aabb<T> merge(const aabb<T>& a, const aabb<T>& b) noexcept {
  using detail::max_of;
  using detail::min_of;
  return {{min_of(a.min.x, b.min.x), min_of(a.min.y, b.min.y), min_of(a.min.z, b.min.z)},
          {max_of(a.max.x, b.max.x), max_of(a.max.y, b.max.y), max_of(a.max.z, b.max.z)}};
}

/// `b` grown by `margin` on every side. Precondition: margin >= 0 (a negative margin may make
/// the box empty).
template <class T>
DISC_HD constexpr aabb<T> inflate(const aabb<T>& b, T margin) noexcept {
  return {{b.min.x - margin, b.min.y - margin, b.min.z - margin},
          {b.max.x + margin, b.max.y + margin, b.max.z + margin}};
}

/// True when the closed boxes share at least one point (touching faces count). False when either
/// is empty.
template <class T>
DISC_HD constexpr bool intersects(const aabb<T>& a, const aabb<T>& b) noexcept {
  return a.min.x <= b.max.x && b.min.x <= a.max.x && a.min.y <= b.max.y && b.min.y <= a.max.y
         && a.min.z <= b.max.z && b.min.z <= a.max.z;
}

/// True when the point lies in the closed box.
template <class T>
DISC_HD constexpr bool contains(const aabb<T>& b, const vec3<T>& p) noexcept {
  return b.min.x <= p.x && p.x <= b.max.x && b.min.y <= p.y && p.y <= b.max.y && b.min.z <= p.z
         && p.z <= b.max.z;
}

/// True when `inner` lies entirely in `outer` (an empty `inner` is contained in anything).
template <class T>
DISC_HD constexpr bool contains(const aabb<T>& outer, const aabb<T>& inner) noexcept {
  return is_empty(inner)
         || (outer.min.x <= inner.min.x && inner.max.x <= outer.max.x && outer.min.y <= inner.min.y
             && inner.max.y <= outer.max.y && outer.min.z <= inner.min.z
             && inner.max.z <= outer.max.z);
}

/// The box of points in both `a` and `b` (empty when they do not intersect).
template <class T>
DISC_HD constexpr aabb<T> intersection(const aabb<T>& a, const aabb<T>& b) noexcept {
  using detail::max_of;
  using detail::min_of;
  return {{max_of(a.min.x, b.min.x), max_of(a.min.y, b.min.y), max_of(a.min.z, b.min.z)},
          {min_of(a.max.x, b.max.x), min_of(a.max.y, b.max.y), min_of(a.max.z, b.max.z)}};
}

/// The volume, 0 for flat and empty boxes.
template <class T>
DISC_HD constexpr T volume(const aabb<T>& b) noexcept {
  return is_empty(b) ? T(0) : (b.max.x - b.min.x) * (b.max.y - b.min.y) * (b.max.z - b.min.z);
}

/// Intersection over union of the volumes, in [0, 1]; 0 when the union has no volume (two flat
/// boxes, for instance).
template <class T>
DISC_HD constexpr T iou(const aabb<T>& a, const aabb<T>& b) noexcept {
  const T inter = volume(intersection(a, b));
  const T uni = volume(a) + volume(b) - inter;
  return uni > T(0) ? inter / uni : T(0);
}

/// The squared Euclidean distance from `p` to the nearest point of `b` (0 inside). Rounded the
/// same way on host and device.
template <class T>
DISC_HD inline T distance_squared(const aabb<T>& b, const vec3<T>& p) noexcept {
  using detail::gap;
  return detail::sum_of_squares(gap(b.min.x, b.max.x, p.x, p.x), gap(b.min.y, b.max.y, p.y, p.y),
                                gap(b.min.z, b.max.z, p.z, p.z));
}

/// The squared Euclidean distance between the nearest points of two boxes (0 when they
/// intersect).
template <class T>
DISC_HD inline T distance_squared(const aabb<T>& a, const aabb<T>& b) noexcept {
  using detail::gap;
  return detail::sum_of_squares(gap(a.min.x, a.max.x, b.min.x, b.max.x),
                                gap(a.min.y, a.max.y, b.min.y, b.max.y),
                                gap(a.min.z, a.max.z, b.min.z, b.max.z));
}

}  // namespace disc

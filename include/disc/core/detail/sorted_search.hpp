// Binary search over a sorted view, callable from host loops and CUDA kernels alike.
#pragma once

#include <disc/core/config.hpp>
#include <disc/core/view.hpp>

#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace disc::detail {

/// The first i in sorted[0, n) with sorted[i] >= x, or n when every element is < x (`sorted`
/// ascending). `x` takes the element type, so the view alone picks T.
template <class T>
DISC_HD std::size_t lower_bound_index(view<T> sorted, std::remove_const_t<T> x) {
  std::size_t lo = 0, hi = sorted.size();
  while (lo < hi) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (sorted[mid] < x)
      lo = mid + 1;
    else
      hi = mid;
  }
  return lo;
}

/// lower_bound_index as a 32-bit index, for arrays indexed by std::uint32_t (the caller keeps
/// the view under 2^32 elements).
template <class T>
DISC_HD std::uint32_t lower_index(view<T> sorted, std::remove_const_t<T> x) {
  return static_cast<std::uint32_t>(lower_bound_index(sorted, x));
}

/// The position of x in `sorted` (ascending), or sorted.size() when it is absent.
template <class T>
DISC_HD std::size_t sorted_find(view<T> sorted, std::remove_const_t<T> x) {
  const std::size_t i = lower_bound_index(sorted, x);
  return i < sorted.size() && sorted[i] == x ? i : sorted.size();
}

}  // namespace disc::detail

// Binary search over a sorted view, callable from host loops and CUDA kernels alike.
#pragma once

#include <disc/core/config.hpp>
#include <disc/core/view.hpp>

#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace disc::detail {

/// One bisection step of a lower-bound search for x over [lo, hi): nothing once the range is
/// empty.
template <class T>
DISC_HD void bisect_lower(view<T> sorted, const std::remove_const_t<T>& x, std::size_t& lo,
                          std::size_t& hi) {
  if (lo >= hi) return;
  const std::size_t mid = lo + (hi - lo) / 2;
  if (sorted[mid] < x)
    lo = mid + 1;
  else
    hi = mid;
}

/// The first i in sorted[0, n) with sorted[i] >= x, or n when every element is < x (`sorted`
/// ascending). `x` takes the element type, so the view alone picks T.
template <class T>
DISC_HD std::size_t lower_bound_index(view<T> sorted, std::remove_const_t<T> x) {
  std::size_t lo = 0, hi = sorted.size();
  while (lo < hi)
    bisect_lower(sorted, x, lo, hi);
  return lo;
}

/// lower_bound_index of a and of b in one loop. A GPU thread's binary search is a chain of
/// dependent loads; two searches stepped together keep two loads in flight, so the pair costs
/// about one search's latency.
template <class T>
DISC_HD void lower_bound_pair(view<T> sorted, std::remove_const_t<T> a, std::remove_const_t<T> b,
                              std::size_t& ia, std::size_t& ib) {
  std::size_t hi_a = sorted.size(), hi_b = sorted.size();
  ia = ib = 0;
  while (ia < hi_a || ib < hi_b) {
    bisect_lower(sorted, a, ia, hi_a);
    bisect_lower(sorted, b, ib, hi_b);
  }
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

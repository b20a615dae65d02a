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

/// lower_bound_index of a and of b in one loop. A GPU thread's binary search is a chain of
/// dependent loads; two searches stepped together keep two loads in flight, so the pair costs
/// about one search's latency.
template <class T>
DISC_HD void lower_bound_pair(view<T> sorted, std::remove_const_t<T> a, std::remove_const_t<T> b,
                              std::size_t& ia, std::size_t& ib) {
  std::size_t lo_a = 0, hi_a = sorted.size(), lo_b = 0, hi_b = sorted.size();
  while (lo_a < hi_a || lo_b < hi_b) {
    const std::size_t mid_a = lo_a + (hi_a - lo_a) / 2, mid_b = lo_b + (hi_b - lo_b) / 2;
    if (lo_a < hi_a) {
      if (sorted[mid_a] < a)
        lo_a = mid_a + 1;
      else
        hi_a = mid_a;
    }
    if (lo_b < hi_b) {
      if (sorted[mid_b] < b)
        lo_b = mid_b + 1;
      else
        hi_b = mid_b;
    }
  }
  ia = lo_a;
  ib = lo_b;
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

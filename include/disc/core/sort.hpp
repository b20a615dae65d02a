// Sorting, de-duplication and vectorised binary search.
#pragma once

#include <disc/core/detail/checks.hpp>
#include <disc/core/detail/thrust_policy.hpp>
#include <disc/core/functional.hpp>
#include <disc/core/view.hpp>

#include <thrust/binary_search.h>
#include <thrust/functional.h>
#include <thrust/sort.h>
#include <thrust/unique.h>

#include <cstddef>
#include <type_traits>

namespace disc {

/// Sorts `keys` ascending, stably. Arithmetic keys with the default order use a radix sort on both
/// backends (CUB on CUDA, per-thread radix runs merged in parallel on the host); a custom
/// strict weak order `comp` uses a merge sort.
template <execution_policy P, viewable Keys,
          class Comp = thrust::less<std::remove_const_t<element_t<Keys>>>>
void sort(const P& policy, Keys&& keys_arg, Comp comp = {}) {
  auto keys = as_view(keys_arg);
  if (keys.size() < 2) return;
  detail::with_thrust(policy, "disc::sort",
                      [&](auto&& tp) { thrust::stable_sort(tp, keys.begin(), keys.end(), comp); });
}

/// Sorts `keys` ascending and applies the same permutation to `values`, stably (equal keys keep
/// their input order, so both backends give identical results).
template <execution_policy P, viewable Keys, viewable Values,
          class Comp = thrust::less<std::remove_const_t<element_t<Keys>>>>
void sort_by_key(const P& policy, Keys&& keys_arg, Values&& values_arg, Comp comp = {}) {
  auto keys = as_view(keys_arg);
  auto values = as_view(values_arg);
  detail::require_equal_sizes(keys.size(), values.size(), "disc::sort_by_key", "keys", "values");
  if (keys.size() < 2) return;
  detail::with_thrust(policy, "disc::sort_by_key", [&](auto&& tp) {
    thrust::stable_sort_by_key(tp, keys.begin(), keys.end(), values.begin(), comp);
  });
}

/// Removes all but the first of each run of equal consecutive elements, in place; returns the new
/// length. Blocks until it is known.
template <execution_policy P, viewable Data, class Eq = equal_to>
std::size_t unique(const P& policy, Data&& data_arg, Eq eq = {}) {
  auto data = as_view(data_arg);
  if (data.size() < 2) return data.size();
  return detail::with_thrust(policy, "disc::unique", [&](auto&& tp) {
    return static_cast<std::size_t>(thrust::unique(tp, data.begin(), data.end(), eq)
                                    - data.begin());
  });
}

/// unique on `keys`, keeping the value of the first key of each run; returns the new length.
template <execution_policy P, viewable Keys, viewable Values, class Eq = equal_to>
std::size_t unique_by_key(const P& policy, Keys&& keys_arg, Values&& values_arg, Eq eq = {}) {
  auto keys = as_view(keys_arg);
  auto values = as_view(values_arg);
  detail::require_equal_sizes(keys.size(), values.size(), "disc::unique_by_key", "keys", "values");
  if (keys.size() < 2) return keys.size();
  return detail::with_thrust(policy, "disc::unique_by_key", [&](auto&& tp) {
    auto ends = thrust::unique_by_key(tp, keys.begin(), keys.end(), values.begin(), eq);
    return static_cast<std::size_t>(ends.first - keys.begin());
  });
}

namespace detail {
template <bool Upper, execution_policy P, class S, class Q, class O>
void bound_search(const P& policy, view<S> sorted, view<Q> queries, view<O> out,
                  const char* where) {
  require_equal_sizes(queries.size(), out.size(), where, "queries", "out");
  if (queries.empty()) return;
  with_thrust(policy, where, [&](auto&& tp) {
    if constexpr (Upper) {
      thrust::upper_bound(tp, sorted.begin(), sorted.end(), queries.begin(), queries.end(),
                          out.begin());
    } else {
      thrust::lower_bound(tp, sorted.begin(), sorted.end(), queries.begin(), queries.end(),
                          out.begin());
    }
  });
}
}  // namespace detail

/// out[i] = the first position in ascending `sorted` whose element is not less than queries[i].
template <execution_policy P, viewable Sorted, viewable Queries, viewable Out>
void lower_bound(const P& policy, Sorted&& sorted, Queries&& queries, Out&& out) {
  detail::bound_search<false>(policy, as_view(sorted), as_view(queries), as_view(out),
                              "disc::lower_bound");
}

/// out[i] = the first position in ascending `sorted` whose element is greater than queries[i].
template <execution_policy P, viewable Sorted, viewable Queries, viewable Out>
void upper_bound(const P& policy, Sorted&& sorted, Queries&& queries, Out&& out) {
  detail::bound_search<true>(policy, as_view(sorted), as_view(queries), as_view(out),
                             "disc::upper_bound");
}

}  // namespace disc

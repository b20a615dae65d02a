// Runs of sorted data without Thrust's reduce_by_key or unique (each of which waits for the
// device twice on CUDA): the runs' starts as CSR offsets from one compaction and one count, and,
// for data sorted by (group, item), the distinct items and groups counted in one scan.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/functional.hpp>
#include <disc/core/numeric.hpp>

#include <cstddef>
#include <cstdint>

namespace disc::detail {

/// Writes the runs of i in [0, n), a run starting wherever head(i) (head(0) must hold), as CSR
/// offsets: starts[r] = the first element of run r, starts[runs] = n. `starts` holds n + 1
/// entries; returns the number of runs (one wait for the device).
template <class P, class Head>
std::size_t run_offsets(const P& policy, std::size_t n, Head head, view<std::uint32_t> starts) {
  const std::size_t runs = select_indices(policy, n, starts.first(n), head);
  fill(policy, starts.subview(runs, 1), static_cast<std::uint32_t>(n));
  return runs;
}

/// The distinct values of sorted `data`, ascending, in a new buffer: one compaction of the runs'
/// first elements and one wait for the device (Thrust's unique waits twice on CUDA).
template <class P, class T, class M>
buffer<T, M> unique_sorted(const P& policy, const buffer<T, M>& data) {
  buffer<std::uint32_t, M> first(policy, data.size());
  const std::size_t u = select_indices(policy, data.size(), first, is_run_head<T>{data.view()});
  buffer<T, M> out(policy, u);
  gather(policy, first.view().first(u), data, out);
  return out;
}

/// Distinct items and distinct groups among a prefix of elements sorted by (group, item).
struct first_counts {
  std::uint32_t items = 0, groups = 0;
};
struct add_first_counts {
  DISC_HD first_counts operator()(first_counts a, first_counts b) const {
    return {a.items + b.items, a.groups + b.groups};
  }
};

/// at[i] = whether sorted element i is the first of its item and of its group, at[n] = none:
/// scanned exclusively, at[i] is then where element i's item and group go, and at[n] the totals.
/// Order gives same_group(i, j) and same_item(i, j) for neighbours j = i - 1.
template <class Order>
struct mark_firsts {
  Order order;
  std::size_t n;
  view<first_counts> at;
  DISC_HD void operator()(std::size_t i) const {
    if (i == n) {
      at[i] = {};
      return;
    }
    const bool group = i == 0 || !order.same_group(i, i - 1);
    const bool item = group || !order.same_item(i, i - 1);
    at[i] = {item ? 1u : 0u, group ? 1u : 0u};
  }
};

/// The exclusive scan of the firsts of n elements sorted as `order` says, in `at` (n + 1
/// entries), with the totals in at[n]. Asynchronous.
template <class P, class Order>
void count_firsts(const P& policy, Order order, std::size_t n, view<first_counts> at) {
  for_each_index(policy, n + 1, mark_firsts<Order>{order, n, at});
  exclusive_scan(policy, at, at, first_counts{}, add_first_counts{});
}

}  // namespace disc::detail

// Bulk helpers of feature_bank. They are free functions because nvcc does not allow extended
// lambdas inside private member functions.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/atomic.hpp>
#include <disc/core/detail/checks.hpp>
#include <disc/core/functional.hpp>
#include <disc/core/numeric.hpp>
#include <disc/features/detail/fold.hpp>
#include <disc/features/patch_grid.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

namespace disc::detail {

/// Whether quality x is negative or not finite (written to hold under -ffast-math).
struct is_bad_quality {
  DISC_HD bool operator()(float x) const { return !(x >= 0.0f && x - x == 0.0f); }
};

/// One row of `channels` features per quality.
template <class U>
void require_observation_sizes(view<const U> f, view<const float> q, std::size_t channels,
                               const char* where) {
  static_assert(feature_scalar<U>, "features must be float or disc::half");
  require(f.size() == q.size() * channels, where,
          "features has " + std::to_string(f.size()) + " values but " + std::to_string(q.size())
              + " rows of " + std::to_string(channels) + " channels were expected");
}

template <execution_policy P, class U>
void check_observations(const P& policy, view<const U> f, view<const float> q, std::size_t channels,
                        const char* where) {
  require_observation_sizes(f, q, channels, where);
  require_accessible(policy, f, where, "features");
  require_accessible(policy, q, where, "qualities");
  require_finite(policy, f, where, "features");
  const std::size_t bad = count_if(policy, q, is_bad_quality{});
  require(bad == 0, where, std::to_string(bad) + " qualities are negative or not finite");
}

template <execution_policy P>
void require_in_range(const P& policy, std::size_t size, view<const std::uint32_t> ids,
                      const char* where, const char* name) {
  require_accessible(policy, ids, where, name);
  const auto n = static_cast<std::uint32_t>(size);
  const std::size_t bad = count_if(policy, ids, is_at_least<std::uint32_t>{n});
  require(bad == 0, where,
          std::to_string(bad) + " " + name + " are >= the bank size " + std::to_string(size));
}

/// uses[src[i]] += 1: counts how often each instance is a merge source.
struct count_source_use {
  view<const std::uint32_t> src;
  view<std::uint32_t> uses;
  DISC_HD void operator()(std::size_t i) const { atomic_fetch_add(uses[src[i]], 1u); }
};

/// Whether pair i clashes: its source is used twice, or its destination is also a source.
struct is_merge_clash {
  view<const std::uint32_t> src, dst, uses;
  DISC_HD std::size_t operator()(std::size_t i) const {
    return uses[src[i]] > 1 || uses[dst[i]] > 0;
  }
};

/// Pairs whose source is listed more than once or whose destination is also a source; `uses`
/// (bank size, zeroed) receives the number of times each instance is a source.
template <execution_policy P>
std::size_t count_merge_clashes(const P& policy, view<const std::uint32_t> src,
                                view<const std::uint32_t> dst, view<std::uint32_t> uses) {
  for_each_index(policy, src.size(), count_source_use{src, uses});
  return transform_reduce(policy, src.size(), is_merge_clash{src, dst, uses}, std::size_t{0});
}

/// remap[ids[i]] = erased.
struct mark_erased {
  view<const std::uint32_t> ids;
  view<std::uint32_t> remap;
  std::uint32_t erased;
  DISC_HD void operator()(std::size_t i) const { remap[ids[i]] = erased; }
};

/// Whether instance i survives the erase: remap[i] is not the erased mark.
struct is_kept {
  view<const std::uint32_t> remap;
  std::uint32_t erased;
  DISC_HD bool operator()(std::uint32_t i) const { return remap[i] != erased; }
};

/// Sets remap[id] = erased for every id (remap zeroed by the caller), writes the ascending
/// survivors to `keep` and returns their number.
template <execution_policy P>
std::size_t mark_and_keep(const P& policy, view<const std::uint32_t> ids, view<std::uint32_t> remap,
                          view<std::uint32_t> keep, std::uint32_t erased) {
  fill(policy, remap, std::uint32_t{0});
  for_each_index(policy, ids.size(), mark_erased{ids, remap, erased});
  return select_indices(policy, remap.size(), keep, is_kept{remap, erased});
}

/// remap[keep[j]] = j: the new index of each survivor.
struct write_new_index {
  view<const std::uint32_t> keep;
  view<std::uint32_t> remap;
  DISC_HD void operator()(std::size_t j) const { remap[keep[j]] = static_cast<std::uint32_t>(j); }
};

/// remap[keep[j]] = j.
template <execution_policy P>
void write_remap(const P& policy, view<const std::uint32_t> keep, view<std::uint32_t> remap) {
  for_each_index(policy, keep.size(), write_new_index{keep, remap});
}

/// Element i of the c-channel rows `to` = the same channel of row keep[i / c] of `from`.
template <class T>
struct gather_row_element {
  view<const std::uint32_t> keep;
  view<T> to;
  view<const T> from;
  std::size_t c;
  DISC_HD void operator()(std::size_t i) const {
    to[i] = from[std::size_t{keep[i / c]} * c + i % c];
  }
};

/// The scalar state of instance j of `to` = that of instance keep[j] of `from`.
template <feature_scalar T>
struct gather_state {
  view<const std::uint32_t> keep;
  bank_views<T> from, to;
  DISC_HD void operator()(std::size_t j) const { to.set_state(j, from.state(keep[j])); }
};

/// Row j of `to` = row keep[j] of `from`, with its scalar state.
template <execution_policy P, feature_scalar T>
void gather_rows(const P& policy, view<const std::uint32_t> keep, bank_views<T> from,
                 bank_views<T> to) {
  const std::size_t c = from.channels;
  for_each_index(policy, keep.size() * c,
                 gather_row_element<T>{keep, to.features, from.features, c});
  for_each_index(policy, keep.size(), gather_state<T>{keep, from, to});
}

}  // namespace disc::detail

// Bulk helpers of feature_bank. They are free functions because nvcc does not allow extended
// lambdas inside private member functions.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/atomic.hpp>
#include <disc/core/detail/checks.hpp>
#include <disc/core/numeric.hpp>
#include <disc/features/detail/fold.hpp>
#include <disc/features/patch_grid.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

namespace disc::detail {

template <feature_scalar T>
struct convert_feature {
  template <class U>
  DISC_HD T operator()(U x) const {
    return from_float<T>(to_float(x));
  }
};

template <execution_policy P, class U>
void check_observations(const P& policy, view<const U> f, view<const float> q, std::size_t channels,
                        const char* where) {
  static_assert(feature_scalar<U>, "features must be float or disc::half");
  require(f.size() == q.size() * channels, where,
          "features has " + std::to_string(f.size()) + " values but " + std::to_string(q.size())
              + " rows of " + std::to_string(channels) + " channels were expected");
  require_accessible(policy, f, where, "features");
  require_accessible(policy, q, where, "qualities");
  require_finite(policy, f, where, "features");
  const std::size_t bad =
      count_if(policy, q, [] DISC_HD(float x) { return !(x >= 0.0f && x - x == 0.0f); });
  require(bad == 0, where, std::to_string(bad) + " qualities are negative or not finite");
}

template <execution_policy P>
void require_in_range(const P& policy, std::size_t size, view<const std::uint32_t> ids,
                      const char* where, const char* name) {
  require_accessible(policy, ids, where, name);
  const auto n = static_cast<std::uint32_t>(size);
  const std::size_t bad = count_if(policy, ids, [=] DISC_HD(std::uint32_t i) { return i >= n; });
  require(bad == 0, where,
          std::to_string(bad) + " " + name + " are >= the bank size " + std::to_string(size));
}

/// Pairs whose source is listed more than once or whose destination is also a source; `uses`
/// (bank size, zeroed) receives the number of times each instance is a source.
template <execution_policy P>
std::size_t count_merge_clashes(const P& policy, view<const std::uint32_t> src,
                                view<const std::uint32_t> dst, view<std::uint32_t> uses) {
  for_each_index(policy, src.size(),
                 [=] DISC_HD(std::size_t i) { atomic_fetch_add(uses[src[i]], 1u); });
  return transform_reduce(
      policy, src.size(),
      [=] DISC_HD(std::size_t i) -> std::size_t { return uses[src[i]] > 1 || uses[dst[i]] > 0; },
      std::size_t{0});
}

/// Sets remap[id] = erased for every id (remap zeroed by the caller), writes the ascending
/// survivors to `keep` and returns their number.
template <execution_policy P>
std::size_t mark_and_keep(const P& policy, view<const std::uint32_t> ids, view<std::uint32_t> remap,
                          view<std::uint32_t> keep, std::uint32_t erased) {
  fill(policy, remap, std::uint32_t{0});
  for_each_index(policy, ids.size(), [=] DISC_HD(std::size_t i) { remap[ids[i]] = erased; });
  return select_indices(policy, remap.size(), keep,
                        [=] DISC_HD(std::uint32_t i) { return remap[i] != erased; });
}

/// remap[keep[j]] = j.
template <execution_policy P>
void write_remap(const P& policy, view<const std::uint32_t> keep, view<std::uint32_t> remap) {
  for_each_index(policy, keep.size(),
                 [=] DISC_HD(std::size_t j) { remap[keep[j]] = static_cast<std::uint32_t>(j); });
}

/// Row j of `to` = row keep[j] of `from`, with its scalar state.
template <execution_policy P, feature_scalar T>
void gather_rows(const P& policy, view<const std::uint32_t> keep, bank_views<T> from,
                 bank_views<T> to) {
  const std::size_t c = from.channels;
  for_each_index(policy, keep.size() * c, [=] DISC_HD(std::size_t i) {
    to.features[i] = from.features[std::size_t{keep[i / c]} * c + i % c];
  });
  for_each_index(policy, keep.size(),
                 [=] DISC_HD(std::size_t j) { to.set_state(j, from.state(keep[j])); });
}

}  // namespace disc::detail

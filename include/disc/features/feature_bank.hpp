// disc::feature_bank: one semantic feature per map instance, with its view quality, accumulated
// quality weight and observation count, fused batch-wise under a fusion rule (fusion.hpp).
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/atomic.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/functional.hpp>
#include <disc/core/fused.hpp>
#include <disc/core/numeric.hpp>
#include <disc/features/detail/bank_ops.hpp>
#include <disc/features/detail/fold.hpp>
#include <disc/features/fusion.hpp>
#include <disc/features/patch_grid.hpp>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>

namespace disc {

namespace detail {
/// Element i of the c-channel rows `from` written to the same channel of row keep[i / c] of `to`:
/// the inverse of gather_row_element, for feature_bank::restore_rows.
template <class T>
struct scatter_row_element {
  view<const std::uint32_t> keep;
  view<T> to;
  view<const T> from;
  std::size_t c;
  DISC_HD void operator()(std::size_t i) const {
    to[std::size_t{keep[i / c]} * c + i % c] = from[i];
  }
};

/// The saved scalar state i (quality, weight, count) written back to instance iv[i].
struct restore_saved_state {
  view<const std::uint32_t> iv;
  view<const float> qv, wv;
  view<const std::uint32_t> cv;
  view<float> dq, dw;
  view<std::uint32_t> dc;
  DISC_HD void operator()(std::size_t i) const {
    dq[iv[i]] = qv[i];
    dw[iv[i]] = wv[i];
    dc[iv[i]] = cv[i];
  }
};

/// 1 when weight w[i] is negative or not finite, else 0.
struct is_bad_weight_at {
  view<const float> w;
  DISC_HD std::size_t operator()(std::size_t i) const {
    return w[i] >= 0.0f && w[i] <= std::numeric_limits<float>::max() ? 0u : 1u;
  }
};
}  // namespace detail

/// Observations grouped by their target instance (a stable sort by target): what fuse and merge
/// compute from their targets. group_targets builds it once for several banks that take the same
/// targets, as disc::mapper's DINO, CLIP and colour banks do.
template <memory_space M>
using target_groups = detail::target_segments<M>;

/// The groups of `targets` for feature_bank's fuse and merge. Blocks.
template <execution_policy P>
target_groups<memory_space_t<P>> group_targets(const P& policy, view<const std::uint32_t> targets) {
  return detail::segment_by_target(policy, targets);
}

/// N x C features of element type T (float or disc::half) in memory space M, contiguous and
/// row-major (row i is instance i), plus per-instance quality, weight and count. Capacity grows
/// geometrically, so appends are amortised O(rows appended). Every mutating call either succeeds
/// or throws `disc::error` and leaves the bank as it was. Move-only.
template <memory_space M, feature_scalar T = float>
class feature_bank {
 public:
  using value_type = T;
  using memory_space = M;
  /// The remap entry of an erased instance.
  static constexpr std::uint32_t erased = std::numeric_limits<std::uint32_t>::max();

  feature_bank() = default;
  /// An empty bank of `channels`-dimensional features. Throws `disc::error` when channels == 0.
  template <policy_for<M> P>
  feature_bank(const P& policy, std::uint32_t channels)
      : features_(policy, 0),
        quality_(policy, 0),
        weight_(policy, 0),
        count_(policy, 0),
        channels_(channels) {
    require(channels > 0, "disc::feature_bank", "channels must be > 0");
  }

  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  [[nodiscard]] std::size_t capacity() const noexcept { return capacity_; }
  [[nodiscard]] std::uint32_t channels() const noexcept { return channels_; }
  /// size() x channels() features; valid until the next mutating call.
  [[nodiscard]] view<const T> features() const noexcept {
    return features_.view().first(size_ * channels_);
  }
  /// Best view quality absorbed by each instance.
  [[nodiscard]] view<const float> quality() const noexcept { return quality_.view().first(size_); }
  /// Sum of the qualities absorbed (the weight of quality_weighted_mean).
  [[nodiscard]] view<const float> weight() const noexcept { return weight_.view().first(size_); }
  /// Observations absorbed (1 for a fresh instance; merges add counts).
  [[nodiscard]] view<const std::uint32_t> counts() const noexcept {
    return count_.view().first(size_);
  }

  /// Ensures capacity() >= n. Throws `disc::error` on allocation failure (bank unchanged).
  template <policy_for<M> P>
  void reserve(const P& policy, std::size_t n) {
    if (n <= capacity_) return;
    features_.resize(policy, n * channels_);
    quality_.resize(policy, n);
    weight_.resize(policy, n);
    count_.resize(policy, n);
    capacity_ = n;
  }

  /// Rows of some instances and the bank's size, as save_rows took them.
  struct saved_rows {
    buffer<std::uint32_t, M> ids;
    buffer<T, M> features;
    buffer<float, M> quality, weight;
    buffer<std::uint32_t, M> count;
    std::size_t size = 0;
  };
  /// The rows of `ids` (those below size()) and size(), for restore_rows to put back. Throws
  /// `disc::error` on allocation failure (bank unchanged either way).
  template <policy_for<M> P>
  saved_rows save_rows(const P& policy, view<const std::uint32_t> ids) const {
    buffer<std::uint32_t, M> below(policy, ids.size());
    below.resize(policy, copy_if(policy, ids, below, is_less_than<std::size_t>{size_}));
    return save_rows(policy, unchecked, below.view());
  }
  /// save_rows of `ids` that are all below size() (see disc::unchecked_t): no filtering pass.
  template <policy_for<M> P>
  saved_rows save_rows(const P& policy, unchecked_t, view<const std::uint32_t> ids) const {
    saved_rows s{buffer<std::uint32_t, M>(policy, ids.size()), {}, {}, {}, {}, size_};
    const std::size_t n = ids.size(), c = channels_;
    s.features = buffer<T, M>(policy, n * c);
    s.quality = buffer<float, M>(policy, n);
    s.weight = buffer<float, M>(policy, n);
    s.count = buffer<std::uint32_t, M>(policy, n);
    for_each_indices(policy, copy_loop(ids, s.ids),
                     index_loop{n * c, detail::gather_row_element<T>{ids, s.features.view(),
                                                                     features_.view(), c}},
                     gather_loop(ids, quality_.view().first(size_), s.quality),
                     gather_loop(ids, weight_.view().first(size_), s.weight),
                     gather_loop(ids, count_.view().first(size_), s.count));
    return s;
  }
  /// Puts rows saved by save_rows back and returns to the size then (rows appended since are
  /// dropped). Allocates nothing: it is what a failed update runs.
  template <policy_for<M> P>
  void restore_rows(const P& policy, const saved_rows& s) {
    const std::size_t n = s.ids.size(), c = channels_;
    for_each_index(
        policy, n * c,
        detail::scatter_row_element<T>{s.ids.view(), features_.view(), s.features.view(), c});
    for_each_index(
        policy, n,
        detail::restore_saved_state{s.ids.view(), s.quality.view(), s.weight.view(), s.count.view(),
                                    quality_.view(), weight_.view(), count_.view()});
    size_ = s.size;
  }

  /// Appends n = qualities.size() instances with the rows of `features` (n x C, float or T) and
  /// quality = weight = qualities[i], count = 1; returns the index of the first. Throws
  /// `disc::error` ("disc::feature_bank::append: ...") on mismatched sizes, non-finite features,
  /// or qualities that are negative or not finite. Blocks.
  template <policy_for<M> P, viewable F, viewable Q>
  std::size_t append(const P& policy, F&& features_arg, Q&& qualities_arg) {
    constexpr const char* where = "disc::feature_bank::append";
    auto f = view<const std::remove_const_t<element_t<F>>>(as_view(features_arg));
    auto q = view<const float>(as_view(qualities_arg));
    detail::check_observations(policy, f, q, channels_, where);
    return append(policy, unchecked, f, q);
  }
  /// append without the scans of features and qualities (see disc::unchecked_t).
  template <policy_for<M> P, viewable F, viewable Q>
  std::size_t append(const P& policy, unchecked_t, F&& features_arg, Q&& qualities_arg) {
    auto f = view<const std::remove_const_t<element_t<F>>>(as_view(features_arg));
    auto q = view<const float>(as_view(qualities_arg));
    detail::require_observation_sizes(f, q, channels_, "disc::feature_bank::append");
    const std::size_t first = size_, n = q.size();
    if (size_ + n > capacity_)
      reserve(policy, std::max({size_ + n, 2 * capacity_, std::size_t{16}}));
    auto dst = features_.view().subview(first * channels_, n * channels_);
    using convert =
        detail::transform_element<decltype(f), decltype(dst), detail::convert_feature<T>>;
    for_each_indices(policy, index_loop{f.size(), convert{f, dst, {}}},
                     copy_loop(q, quality_.view().subview(first, n)),
                     copy_loop(q, weight_.view().subview(first, n)),
                     fill_loop(count_.view().subview(first, n), std::uint32_t{1}));
    size_ += n;
    return first;
  }

  /// Overwrites every instance's accumulated weight and count (restoring a saved bank after
  /// append set them to {quality, 1}). Throws `disc::error` ("disc::feature_bank::assign_states:
  /// ...") when the sizes differ from size() or a weight is negative or not finite (bank
  /// unchanged). Blocks.
  template <policy_for<M> P, viewable Weights, viewable Counts>
  void assign_states(const P& policy, Weights&& weights_arg, Counts&& counts_arg) {
    constexpr const char* where = "disc::feature_bank::assign_states";
    auto w = view<const float>(as_view(weights_arg));
    auto c = view<const std::uint32_t>(as_view(counts_arg));
    detail::require_equal_sizes(w.size(), size_, where, "weights", "size()");
    detail::require_equal_sizes(c.size(), size_, where, "counts", "size()");
    detail::require_accessible(policy, w, where, "weights");
    detail::require_accessible(policy, c, where, "counts");
    const std::size_t bad =
        transform_reduce(policy, size_, detail::is_bad_weight_at{w}, std::size_t{0}, plus{});
    require(bad == 0, where, std::to_string(bad) + " weights are negative or not finite");
    copy(policy, w, weight_.view().first(size_));
    copy(policy, c, count_.view().first(size_));
  }

  /// Fuses observation i (row i of `observations`, M x C, float or T, with quality
  /// qualities[i]) into instance targets[i] under `rule`. Many observations may share a target:
  /// they are folded in their order in the batch, so the result is deterministic and the same on
  /// both backends. Throws `disc::error` ("disc::feature_bank::fuse: ...") on mismatched sizes,
  /// targets >= size(), non-finite features or negative/non-finite qualities. Blocks.
  template <policy_for<M> P, fusion_rule R, viewable Targets, viewable F, viewable Q>
  void fuse(const P& policy, R rule, Targets&& targets_arg, F&& observations_arg,
            Q&& qualities_arg) {
    constexpr const char* where = "disc::feature_bank::fuse";
    auto targets = view<const std::uint32_t>(as_view(targets_arg));
    auto f = view<const std::remove_const_t<element_t<F>>>(as_view(observations_arg));
    auto q = view<const float>(as_view(qualities_arg));
    detail::check_observations(policy, f, q, channels_, where);
    detail::require_equal_sizes(targets.size(), q.size(), where, "targets", "qualities");
    detail::require_in_range(policy, size_, targets, where, "targets");
    fuse(policy, unchecked, rule, targets, f, q);
  }
  /// fuse without the scans of features, qualities and targets (see disc::unchecked_t).
  template <policy_for<M> P, fusion_rule R, viewable Targets, viewable F, viewable Q>
  void fuse(const P& policy, unchecked_t, R rule, Targets&& targets_arg, F&& observations_arg,
            Q&& qualities_arg) {
    constexpr const char* where = "disc::feature_bank::fuse";
    auto targets = view<const std::uint32_t>(as_view(targets_arg));
    auto f = view<const std::remove_const_t<element_t<F>>>(as_view(observations_arg));
    auto q = view<const float>(as_view(qualities_arg));
    detail::require_observation_sizes(f, q, channels_, where);
    detail::require_equal_sizes(targets.size(), q.size(), where, "targets", "qualities");
    if (targets.empty()) return;
    fuse(policy, unchecked, rule, group_targets(policy, targets), f, q);
  }
  /// fuse, unchecked, with targets grouped by group_targets.
  template <policy_for<M> P, fusion_rule R, viewable F, viewable Q>
  void fuse(const P& policy, unchecked_t, R rule, const target_groups<M>& targets,
            F&& observations_arg, Q&& qualities_arg) {
    constexpr const char* where = "disc::feature_bank::fuse";
    auto f = view<const std::remove_const_t<element_t<F>>>(as_view(observations_arg));
    auto q = view<const float>(as_view(qualities_arg));
    detail::require_observation_sizes(f, q, channels_, where);
    detail::require_equal_sizes(targets.order.size(), q.size(), where, "targets", "qualities");
    using U = std::remove_const_t<element_t<F>>;
    detail::fold_segments(policy, rule, views(), detail::external_observations<U>{f, q, channels_},
                          targets);
  }

  /// Merges instance sources[i] into instance destinations[i] under `rule` (the source acts as
  /// an observation carrying its quality, weight and count); sources are left in place, so erase
  /// them afterwards. Merge chains are expressed as successive calls. Throws `disc::error`
  /// ("disc::feature_bank::merge: ...") on mismatched sizes, indices >= size(), a source listed
  /// twice, or a destination that is also a source in the same batch. Blocks.
  template <policy_for<M> P, fusion_rule R, viewable Src, viewable Dst>
  void merge(const P& policy, R rule, Src&& sources_arg, Dst&& destinations_arg) {
    constexpr const char* where = "disc::feature_bank::merge";
    auto src = view<const std::uint32_t>(as_view(sources_arg));
    auto dst = view<const std::uint32_t>(as_view(destinations_arg));
    detail::require_equal_sizes(src.size(), dst.size(), where, "sources", "destinations");
    detail::require_in_range(policy, size_, src, where, "sources");
    detail::require_in_range(policy, size_, dst, where, "destinations");
    if (src.empty()) return;
    buffer<std::uint32_t, M> uses(policy, size_);
    fill(policy, uses, std::uint32_t{0});
    auto u = uses.view();
    const std::size_t clashes = detail::count_merge_clashes(policy, src, dst, u);
    require(clashes == 0, where,
            std::to_string(clashes) + " pairs have a source listed twice or a destination that "
                                      "is also a source");
    merge(policy, unchecked, rule, src, dst);
  }
  /// merge without the scans for indices out of range and clashing pairs (see
  /// disc::unchecked_t): the batch must satisfy what merge checks.
  template <policy_for<M> P, fusion_rule R, viewable Src, viewable Dst>
  void merge(const P& policy, unchecked_t, R rule, Src&& sources_arg, Dst&& destinations_arg) {
    auto src = view<const std::uint32_t>(as_view(sources_arg));
    auto dst = view<const std::uint32_t>(as_view(destinations_arg));
    detail::require_equal_sizes(src.size(), dst.size(), "disc::feature_bank::merge", "sources",
                                "destinations");
    if (src.empty()) return;
    merge(policy, unchecked, rule, src, group_targets(policy, dst));
  }
  /// merge, unchecked, with the destinations grouped by group_targets.
  template <policy_for<M> P, fusion_rule R, viewable Src>
  void merge(const P& policy, unchecked_t, R rule, Src&& sources_arg,
             const target_groups<M>& destinations) {
    auto src = view<const std::uint32_t>(as_view(sources_arg));
    detail::require_equal_sizes(src.size(), destinations.order.size(), "disc::feature_bank::merge",
                                "sources", "destinations");
    detail::fold_segments(policy, rule, views(), detail::bank_observations<T>{views(), src},
                          destinations);
  }

  /// Removes the instances listed in `ids` (duplicates allowed) and compacts the rest, keeping
  /// their order; returns remap (old size() values): the new index of each old instance, or
  /// `erased`. Throws `disc::error` ("disc::feature_bank::erase: ...") on ids >= size(). Blocks.
  template <policy_for<M> P, viewable Ids>
  buffer<std::uint32_t, M> erase(const P& policy, Ids&& ids_arg) {
    constexpr const char* where = "disc::feature_bank::erase";
    auto ids = view<const std::uint32_t>(as_view(ids_arg));
    detail::require_in_range(policy, size_, ids, where, "ids");
    buffer<std::uint32_t, M> remap(policy, size_);
    buffer<std::uint32_t, M> keep(policy, size_);
    const std::size_t n = detail::mark_and_keep(policy, ids, remap.view(), keep.view(), erased);
    feature_bank next(policy, channels_);
    next.reserve(policy, n);
    detail::gather_rows(policy, keep.view().first(n), views(), next.views());
    detail::write_remap(policy, keep.view().first(n), remap.view());
    next.size_ = n;
    *this = std::move(next);
    return remap;
  }

 private:
  detail::bank_views<T> views() {
    return {features_.view(), quality_.view(), weight_.view(), count_.view(), channels_};
  }

  buffer<T, M> features_;
  buffer<float, M> quality_, weight_;
  buffer<std::uint32_t, M> count_;
  std::size_t size_ = 0, capacity_ = 0;
  std::uint32_t channels_ = 0;
};

}  // namespace disc

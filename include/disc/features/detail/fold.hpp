// The batched, deterministic fold behind feature_bank::fuse and feature_bank::merge.
//
// Observations are stably sorted by target, so each target's observations form one segment in
// their original order. One thread per (segment, channel) folds the segment sequentially in float
// (identical arithmetic on both backends), recomputing the cheap scalar state in every channel
// thread; a second pass, per segment, writes the new scalar state, so no thread reads state that
// another thread of the same pass writes.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/functional.hpp>
#include <disc/core/fused.hpp>
#include <disc/core/sort.hpp>
#include <disc/features/fusion.hpp>
#include <disc/features/half.hpp>

#include <cstddef>
#include <cstdint>

namespace disc::detail {

/// The per-instance arrays of a bank, as views.
template <feature_scalar T>
struct bank_views {
  view<T> features;
  view<float> quality;
  view<float> weight;
  view<std::uint32_t> count;
  std::size_t channels;

  DISC_HD fusion_state state(std::size_t i) const { return {quality[i], weight[i], count[i]}; }
  DISC_HD void set_state(std::size_t i, fusion_state s) const {
    quality[i] = s.quality;
    weight[i] = s.weight;
    count[i] = s.count;
  }
};

/// New observations: row i of `features`, with quality q[i], as the state {q, q, 1}.
template <feature_scalar U>
struct external_observations {
  view<const U> features;
  view<const float> quality;
  std::size_t channels;
  DISC_HD float feature(std::size_t i, std::size_t c) const {
    return to_float(features[i * channels + c]);
  }
  DISC_HD fusion_state state(std::size_t i) const { return {quality[i], quality[i], 1u}; }
};

/// Instances of the bank itself (for merge): observation i is instance source[i].
template <feature_scalar T>
struct bank_observations {
  bank_views<T> bank;
  view<const std::uint32_t> source;
  DISC_HD float feature(std::size_t i, std::size_t c) const {
    return to_float(bank.features[std::size_t{source[i]} * bank.channels + c]);
  }
  DISC_HD fusion_state state(std::size_t i) const { return bank.state(source[i]); }
};

/// The segments of observations sorted by target.
template <memory_space M>
struct target_segments {
  buffer<std::uint32_t, M> order;   ///< observation indices, grouped by target, stable
  buffer<std::uint32_t, M> target;  ///< sorted targets (one per observation)
  buffer<std::uint32_t, M> start;   ///< first position of each segment
  std::size_t segments = 0;
};

/// The observations sorted by target, segments not yet found.
template <execution_policy P>
target_segments<memory_space_t<P>> sort_by_target(const P& policy,
                                                  view<const std::uint32_t> targets) {
  using M = memory_space_t<P>;
  target_segments<M> s;
  s.order = buffer<std::uint32_t, M>(policy, targets.size());
  s.target = buffer<std::uint32_t, M>(policy, targets.size());
  s.start = buffer<std::uint32_t, M>(policy, targets.size());
  for_each_indices(policy, copy_loop(targets, s.target), sequence_loop(s.order));
  sort_by_key(policy, s.target, s.order);
  return s;
}

/// The segments of `targets`, counted (one wait for the device).
template <execution_policy P>
target_segments<memory_space_t<P>> segment_by_target(const P& policy,
                                                     view<const std::uint32_t> targets) {
  auto s = sort_by_target(policy, targets);
  auto t = view<const std::uint32_t>(s.target.view());
  s.segments = select_indices(policy, t.size(), s.start, is_run_head<std::uint32_t>{t});
  return s;
}

/// The segments of `targets`, for a caller that knows how many distinct targets there are:
/// nothing waits.
template <execution_policy P>
target_segments<memory_space_t<P>> segment_by_target(const P& policy,
                                                     view<const std::uint32_t> targets,
                                                     std::size_t distinct) {
  auto s = sort_by_target(policy, targets);
  auto t = view<const std::uint32_t>(s.target.view());
  select_indices_known(policy, t.size(), s.start.view().first(distinct),
                       is_run_head<std::uint32_t>{t});
  s.segments = distinct;
  return s;
}

/// Element i = s * channels + c of the fold: channel c of segment s's target, folded over the
/// observations at `order` positions [start[s], start[s + 1]) (up to n for the last segment).
template <fusion_rule R, feature_scalar T, class Obs>
struct fold_segment_channel {
  R rule;
  bank_views<T> bank;
  Obs obs;
  view<const std::uint32_t> order, target, start;
  std::size_t n, segments, channels;
  DISC_HD void operator()(std::size_t i) const {
    const std::size_t s = i / channels, c = i % channels;
    const std::size_t end = s + 1 < segments ? start[s + 1] : n;
    const std::size_t t = target[start[s]];
    fusion_state state = bank.state(t);
    float f = to_float(bank.features[t * channels + c]);
    for (std::size_t e = start[s]; e < end; ++e) {
      const fusion_state in = obs.state(order[e]);
      const fusion_step w = rule.step(state, in);
      f = w.keep * f + w.take * obs.feature(order[e], c);
      state = absorb(state, in);
    }
    bank.features[t * channels + c] = from_float<T>(f);
  }
};

/// The new scalar state of segment s's target, after its observations (the second pass).
template <feature_scalar T, class Obs>
struct fold_segment_state {
  bank_views<T> bank;
  Obs obs;
  view<const std::uint32_t> order, target, start;
  std::size_t n, segments;
  DISC_HD void operator()(std::size_t s) const {
    const std::size_t end = s + 1 < segments ? start[s + 1] : n;
    const std::size_t t = target[start[s]];
    fusion_state state = bank.state(t);
    for (std::size_t e = start[s]; e < end; ++e)
      state = absorb(state, obs.state(order[e]));
    bank.set_state(t, state);
  }
};

template <execution_policy P, fusion_rule R, feature_scalar T, class Obs>
void fold_segments(const P& policy, R rule, bank_views<T> bank, Obs obs,
                   const target_segments<memory_space_t<P>>& seg) {
  const std::size_t segments = seg.segments, channels = bank.channels;
  for_each_index(
      policy, segments * channels,
      fold_segment_channel<R, T, Obs>{rule, bank, obs, seg.order.view(), seg.target.view(),
                                      seg.start.view(), seg.order.size(), segments, channels});
  for_each_index(policy, segments,
                 fold_segment_state<T, Obs>{bank, obs, seg.order.view(), seg.target.view(),
                                            seg.start.view(), seg.order.size(), segments});
}

}  // namespace disc::detail

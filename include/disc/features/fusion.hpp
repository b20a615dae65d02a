// Fusion rules: how an instance's feature absorbs a new observation (or a merged instance).
//
// A rule looks at the instance's state and the incoming one and returns two weights; the fused
// feature is keep * old + take * incoming, computed in float per channel, and the state becomes
// {max quality, summed weight, summed count} for every rule. Observations of one batch are
// folded in their original order, so a rule never needs to be commutative.
#pragma once

#include <disc/core/config.hpp>

#include <concepts>
#include <cstdint>
#include <type_traits>

namespace disc {

/// What a rule knows about an instance or an observation: its view quality (the best one seen
/// for an instance), its accumulated quality weight and how many observations it holds (a new
/// observation: {Q, Q, 1}).
struct fusion_state {
  float quality = 0;
  float weight = 0;
  std::uint32_t count = 0;
};

/// fused = keep * old + take * incoming.
struct fusion_step {
  float keep = 1;
  float take = 0;
};

/// A fusion rule: a trivially copyable type with a DISC_HD `step(old, incoming)`.
template <class R>
concept fusion_rule = std::is_trivially_copyable_v<R> && requires(const R& r, fusion_state a,
                                                                  fusion_state b) {
  { r.step(a, b) } -> std::same_as<fusion_step>;
};

/// DISC: an instance keeps the single best view; the incoming feature replaces the old one only
/// when its quality is strictly higher (ties keep the existing feature; among equal new
/// observations of a batch the first one wins).
struct keep_best_quality {
  DISC_HD fusion_step step(fusion_state old, fusion_state in) const {
    return in.quality > old.quality ? fusion_step{0.0f, 1.0f} : fusion_step{1.0f, 0.0f};
  }
};

/// Mean weighted by view quality: sum Q_i f_i / sum Q_i over everything absorbed. When both
/// weights are 0 the old feature is kept.
struct quality_weighted_mean {
  DISC_HD fusion_step step(fusion_state old, fusion_state in) const {
    const float total = old.weight + in.weight;
    if (!(total > 0.0f)) return {1.0f, 0.0f};
    return {old.weight / total, in.weight / total};
  }
};

/// ConceptGraphs: the running mean over observations, weighted by observation count.
struct count_weighted_mean {
  DISC_HD fusion_step step(fusion_state old, fusion_state in) const {
    const float total = static_cast<float>(old.count) + static_cast<float>(in.count);
    if (!(total > 0.0f)) return {1.0f, 0.0f};
    return {static_cast<float>(old.count) / total, static_cast<float>(in.count) / total};
  }
};

/// BBQ: fused = (1 - alpha) * old + alpha * incoming, alpha = 0.8 by default.
struct exponential_moving_average {
  float alpha = 0.8f;
  DISC_HD fusion_step step(fusion_state, fusion_state) const { return {1.0f - alpha, alpha}; }
};

/// The state after absorbing `in`, the same for every rule.
DISC_HD inline fusion_state absorb(fusion_state old, fusion_state in) {
  return {in.quality > old.quality ? in.quality : old.quality, old.weight + in.weight,
          old.count + in.count};
}

}  // namespace disc

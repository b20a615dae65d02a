// Member definitions of disc::sim::simulated_models (included at the end of models.hpp).
#pragma once

#include <disc/sim/models.hpp>

#include <cmath>
#include <string>
#include <vector>

namespace disc::sim {

namespace detail {
inline constexpr std::uint64_t key_class = 1ull << 40, key_instance = 2ull << 40,
                               key_dino_instance = 3ull << 40, key_dino_class = 4ull << 40,
                               key_text = 5ull << 40;

inline void check_model_config(const model_config& c, const char* where) {
  const auto& f = c.features;
  const auto& g = c.segmenter;
  require(f.clip_channels > 0 && f.dino_channels > 0 && f.grid_rows > 0 && f.grid_cols > 0
              && f.dino_grid_rows > 0 && f.dino_grid_cols > 0,
          where, "channel counts and grid sizes must be positive");
  for (float v : {f.clip_instance_spread, f.clip_view_noise, f.dino_class_share, f.dino_view_noise,
                  f.text_noise, g.split_area, g.merge_area, g.confidence_spread})
    require(std::isfinite(v) && v >= 0, where, "model parameters must be finite and >= 0");
  for (float p : {f.clip_bleed, g.split_probability, g.merge_probability, g.miss_probability,
                  g.morph_probability, g.confidence})
    require(p >= 0 && p <= 1, where, "probabilities, bleed and confidence must be in [0, 1]");
  require(g.morph_radius >= 0 && g.morph_radius <= 3, where, "morph_radius must be in [0, 3]");
}
}  // namespace detail

template <memory_space M>
template <policy_for<M> P>
simulated_models<M>::simulated_models(const P& policy, const scene& s, const model_config& config)
    : config_(config), instances_(static_cast<std::uint32_t>(s.instances.size())) {
  detail::check_model_config(config, "disc::sim::simulated_models");
  const auto& f = config.features;
  const std::size_t n = std::size_t{instances_} + 1;
  std::vector<std::uint32_t> cls(n, class_id::none);
  for (const auto& in : s.instances)
    cls[in.id] = in.class_id;
  std::vector<std::vector<float>> proto(class_count), dproto(class_count);
  for (std::uint32_t c = 0; c < class_count; ++c) {
    proto[c] = detail::random_direction(config.seed, detail::key_class + c, f.clip_channels);
    dproto[c] = detail::random_direction(config.seed, detail::key_dino_class + c, f.dino_channels);
  }
  std::vector<float> clip(n * f.clip_channels), dino(n * f.dino_channels);
  for (std::size_t i = 0; i < n; ++i) {
    const auto e =
        i == 0 ? proto[0]
               : detail::blend(
                   proto[cls[i]],
                   detail::random_direction(config.seed, detail::key_instance + i, f.clip_channels),
                   f.clip_instance_spread);
    const auto d = detail::blend(
        detail::random_direction(config.seed, detail::key_dino_instance + i, f.dino_channels),
        dproto[cls[i]], f.dino_class_share);
    std::copy(e.begin(), e.end(), clip.begin() + static_cast<std::ptrdiff_t>(i * f.clip_channels));
    std::copy(d.begin(), d.end(), dino.begin() + static_cast<std::ptrdiff_t>(i * f.dino_channels));
  }
  text_.resize(std::size_t{class_count} * f.clip_channels);
  for (std::uint32_t c = 0; c < class_count; ++c) {
    const auto t = detail::blend(
        proto[c], detail::random_direction(config.seed, detail::key_text + c, f.clip_channels),
        f.text_noise);
    std::copy(t.begin(), t.end(),
              text_.begin() + static_cast<std::ptrdiff_t>(std::size_t{c} * f.clip_channels));
  }
  class_of_ = to_buffer(policy, cls);
  clip_ = to_buffer(policy, clip);
  dino_ = to_buffer(policy, dino);
}

namespace detail {
/// Whether instance id `id` lies above the scene's ids 1 .. instances.
struct is_above_instances {
  std::uint32_t instances;
  DISC_HD bool operator()(std::uint32_t id) const { return id > instances; }
};

template <execution_policy P>
void check_frame(const P& policy, view<const std::uint32_t> instance, int width, int height,
                 std::uint32_t instances, const char* where) {
  require(width > 0 && height > 0, where, "image size must be positive");
  const std::size_t n = std::size_t(width) * std::size_t(height);
  require(instance.size() == n, where,
          "instance has " + std::to_string(instance.size()) + " values but the image has "
              + std::to_string(n) + " pixels");
  disc::detail::require_accessible(policy, instance, where, "instance");
  const std::size_t bad = count_if(policy, instance, is_above_instances{instances});
  require(bad == 0, where,
          std::to_string(bad) + " pixels hold instance ids above the scene's "
              + std::to_string(instances));
}
}  // namespace detail

namespace detail {

inline segment_params make_segment_params(const segmenter_config& g, std::uint64_t seed,
                                          std::uint64_t frame, std::size_t pixels) {
  segment_params p;
  p.seed = seed ^ 0x5e9u, p.frame = frame;
  p.split_px = static_cast<std::uint32_t>(std::ceil(g.split_area * static_cast<float>(pixels)));
  p.merge_px = static_cast<std::uint32_t>(std::ceil(g.merge_area * static_cast<float>(pixels)));
  p.min_area = std::max(1u, g.min_area);
  p.split_probability = g.split_probability, p.merge_probability = g.merge_probability;
  p.miss_probability = g.miss_probability, p.morph_probability = g.morph_probability;
  p.morph_radius = g.morph_radius, p.segment_structure = g.segment_structure;
  p.confidence = g.confidence, p.confidence_spread = g.confidence_spread;
  return p;
}

/// Passes 1-3 of the segmenter: statistics, decisions, each pixel's slot and each slot's area.
template <memory_space M>
struct slot_assignment {
  buffer<instance_stats, M> stats;
  buffer<instance_decision, M> decisions;
  buffer<std::uint32_t, M> slots, area;
};

/// Pass 1 of the segmenter for pixel i (see gather_stats).
struct gather_pixel_stats {
  const std::uint32_t* inst;
  int width, height;
  instance_stats* st;
  std::uint64_t seed, frame;
  DISC_HD void operator()(std::size_t i) const {
    gather_stats(inst, i, width, height, st, seed, frame);
  }
};

/// Pass 2 for instance a: its decision from its statistics (see decide).
struct decide_instance {
  instance_decision* dec;
  const instance_stats* st;
  const std::uint32_t* cls;
  segment_params p;
  DISC_HD void operator()(std::size_t a) const {
    dec[a] = decide(static_cast<std::uint32_t>(a), st, cls, p);
  }
};

/// Pass 3 for pixel i: its slot (see slot_of), counted in the slot's area.
struct assign_pixel_slot {
  const std::uint32_t* inst;
  int width;
  const instance_stats* st;
  const instance_decision* dec;
  std::uint32_t* sl;
  std::uint32_t* ar;
  DISC_HD void operator()(std::size_t i) const {
    const std::uint32_t s = slot_of(inst, i, width, st, dec);
    sl[i] = s;
    if (s != no_slot) atomic_fetch_add(ar[s], 1u);
  }
};

template <execution_policy P>
slot_assignment<memory_space_t<P>> assign_slots(const P& policy, const std::uint32_t* inst,
                                                int width, int height, std::size_t instances,
                                                const std::uint32_t* cls, const segment_params& p) {
  using M = memory_space_t<P>;
  const std::size_t n = std::size_t(width) * std::size_t(height);
  slot_assignment<M> r{buffer<instance_stats, M>(policy, instances),
                       buffer<instance_decision, M>(policy, instances),
                       buffer<std::uint32_t, M>(policy, n),
                       buffer<std::uint32_t, M>(policy, instances * slots_per_instance)};
  fill(policy, r.stats, instance_stats{});
  fill(policy, r.area, 0u);
  for_each_index(policy, n,
                 gather_pixel_stats{inst, width, height, r.stats.data(), p.seed, p.frame});
  for_each_index(policy, instances, decide_instance{r.decisions.data(), r.stats.data(), cls, p});
  for_each_index(policy, n,
                 assign_pixel_slot{inst, width, r.stats.data(), r.decisions.data(), r.slots.data(),
                                   r.area.data()});
  return r;
}

/// Writes kp[s] = 1 where slot s has at least min_area pixels (it becomes a mask).
struct keep_large_slot {
  const std::uint32_t* ar;
  std::uint32_t min_area;
  std::uint32_t* kp;
  DISC_HD void operator()(std::size_t s) const { kp[s] = ar[s] >= min_area ? 1u : 0u; }
};

/// Writes the confidence, source instance and morphology mode of kept slot s's mask ix[s].
struct write_mask_attributes {
  const std::uint32_t *kp, *ix, *ar;
  const instance_decision* dec;
  segment_params p;
  float* conf;
  std::uint32_t* src;
  std::uint8_t* md;
  DISC_HD void operator()(std::size_t s) const {
    if (kp[s] == 0) return;
    const std::uint32_t m = ix[s], a = static_cast<std::uint32_t>(s / slots_per_instance);
    conf[m] = slot_confidence(static_cast<std::uint32_t>(s), ar[s], dec[a].parts > 1, p);
    src[m] = a;
    md[m] = static_cast<std::uint8_t>(morph_mode(static_cast<std::uint32_t>(s), p));
  }
};

/// Writes pr[i] = pixel i's label before morphology: its slot's mask + 1, or 0.
struct write_pre_label {
  const std::uint32_t *sl, *kp, *ix;
  std::int32_t* pr;
  DISC_HD void operator()(std::size_t i) const {
    const std::uint32_t s = sl[i];
    pr[i] = s != no_slot && kp[s] != 0 ? static_cast<std::int32_t>(ix[s] + 1) : 0;
  }
};

/// Writes lb[i] = pixel i's label after its mask's morphology (none for radius 0).
struct write_morphed_label {
  std::int32_t* lb;
  int radius;
  const std::int32_t* pr;
  int width, height;
  const std::uint8_t* md;
  DISC_HD void operator()(std::size_t i) const {
    lb[i] = radius > 0 ? morph_pixel(pr, i, width, height, md, radius) : pr[i];
  }
};

}  // namespace detail

template <memory_space M>
template <policy_for<M> P>
simulated_masks<M> simulated_models<M>::segment(const P& policy, view<const std::uint32_t> instance,
                                                int width, int height, std::uint64_t frame) const {
  using namespace detail;
  detail::check_frame(policy, instance, width, height, instances_,
                      "disc::sim::simulated_models::segment");
  const std::size_t n = std::size_t(width) * std::size_t(height), ni = std::size_t{instances_} + 1;
  const std::size_t ns = ni * slots_per_instance;
  const segment_params p = make_segment_params(config_.segmenter, config_.seed, frame, n);
  const auto sa = assign_slots(policy, instance.data(), width, height, ni, class_of_.data(), p);
  // Slots with enough pixels become masks, numbered in slot order (instance, then part).
  buffer<std::uint32_t, M> keep(policy, ns), index(policy, ns);
  for_each_index(policy, ns, keep_large_slot{sa.area.data(), p.min_area, keep.data()});
  exclusive_scan(policy, keep, index, 0u);
  simulated_masks<M> out;
  out.count = reduce(policy, keep, 0u);
  out.width = width, out.height = height;
  out.labels = buffer<std::int32_t, M>(policy, n);
  out.confidence = buffer<float, M>(policy, out.count);
  out.source_instance = buffer<std::uint32_t, M>(policy, out.count);
  buffer<std::uint8_t, M> mode(policy, out.count);
  buffer<std::int32_t, M> pre(policy, n);
  for_each_index(
      policy, ns,
      write_mask_attributes{keep.data(), index.data(), sa.area.data(), sa.decisions.data(), p,
                            out.confidence.data(), out.source_instance.data(), mode.data()});
  for_each_index(policy, n,
                 write_pre_label{sa.slots.data(), keep.data(), index.data(), pre.data()});
  for_each_index(policy, n,
                 write_morphed_label{out.labels.data(), p.morph_radius, pre.data(), width, height,
                                     mode.data()});
  return out;
}

namespace detail {
/// Writes mx[q] = patch q's instance weights (see patch_weights).
struct write_patch_weights {
  patch_mix* mx;
  const std::uint32_t* inst;
  mix_params mp;
  DISC_HD void operator()(std::size_t q) const { mx[q] = patch_weights(q, inst, mp); }
};

/// Writes out[e] = channel e % channels of patch e / channels before normalisation.
struct write_mixed_value {
  float* out;
  std::uint32_t channels;
  const patch_mix* mx;
  const float* table;
  mix_params mp;
  DISC_HD void operator()(std::size_t e) const {
    const std::size_t q = e / channels;
    out[e] = mixed_value(mx[q], q, static_cast<std::uint32_t>(e % channels), table, mp);
  }
};

/// Normalises row q (channels values) of `values`: a patch's features, or the global embedding
/// as the only row.
struct normalise_row {
  float* values;
  std::uint32_t channels;
  DISC_HD void operator()(std::size_t q) const { normalise(values + q * channels, channels); }
};

/// Writes glob[c] = the sum of channel c over the patches' features, in patch order.
struct sum_patch_channel {
  float* glob;
  const float* out;
  std::size_t patches;
  std::uint32_t channels;
  DISC_HD void operator()(std::size_t c) const {
    float s = 0;
    for (std::size_t q = 0; q < patches; ++q)
      s = add_rn(s, out[q * channels + c]);
    glob[c] = s;
  }
};

template <execution_policy P>
simulated_grid<memory_space_t<P>> mix_grid(const P& policy, view<const std::uint32_t> instance,
                                           int width, int height, std::uint32_t instances,
                                           mix_params mp, const float* table, const char* where) {
  using M = memory_space_t<P>;
  check_frame(policy, instance, width, height, instances, where);
  require(mp.layout.grid_rows <= static_cast<std::uint32_t>(height)
              && mp.layout.grid_cols <= static_cast<std::uint32_t>(width),
          where, "the patch grid is finer than the image");
  mp.layout.image_rows = static_cast<std::uint32_t>(height);
  mp.layout.image_cols = static_cast<std::uint32_t>(width);
  simulated_grid<M> g;
  g.rows = mp.layout.grid_rows, g.cols = mp.layout.grid_cols, g.channels = mp.channels;
  g.image_rows = mp.layout.image_rows, g.image_cols = mp.layout.image_cols;
  const std::size_t patches = mp.layout.patch_count();
  const std::uint32_t channels = mp.channels;
  g.features = buffer<float, M>(policy, patches * channels);
  g.global_embedding = buffer<float, M>(policy, channels);
  // Weights per patch, values per (patch, channel), then normalisation per patch: every
  // kernel has enough threads to fill a GPU.
  buffer<patch_mix, M> mixes(policy, patches);
  for_each_index(policy, patches, write_patch_weights{mixes.data(), instance.data(), mp});
  for_each_index(policy, patches * channels,
                 write_mixed_value{g.features.data(), channels, mixes.data(), table, mp});
  for_each_index(policy, patches, normalise_row{g.features.data(), channels});
  // The global embedding: the normalised sum of the patch features.
  for_each_index(
      policy, channels,
      sum_patch_channel{g.global_embedding.data(), g.features.data(), patches, channels});
  for_each_index(policy, 1, normalise_row{g.global_embedding.data(), channels});
  return g;
}
}  // namespace detail

}  // namespace disc::sim

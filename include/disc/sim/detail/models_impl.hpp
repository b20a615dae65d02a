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
template <execution_policy P>
void check_frame(const P& policy, view<const std::uint32_t> instance, int width, int height,
                 std::uint32_t instances, const char* where) {
  require(width > 0 && height > 0, where, "image size must be positive");
  const std::size_t n = std::size_t(width) * std::size_t(height);
  require(instance.size() == n, where,
          "instance has " + std::to_string(instance.size()) + " values but the image has "
              + std::to_string(n) + " pixels");
  disc::detail::require_accessible(policy, instance, where, "instance");
  const std::size_t bad =
      count_if(policy, instance, [=] DISC_HD(std::uint32_t id) { return id > instances; });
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
  instance_stats* st = r.stats.data();
  instance_decision* dec = r.decisions.data();
  std::uint32_t* sl = r.slots.data();
  std::uint32_t* ar = r.area.data();
  const std::uint64_t seed = p.seed, frame = p.frame;
  for_each_index(policy, n, [=] DISC_HD(std::size_t i) {
    gather_stats(inst, i, width, height, st, seed, frame);
  });
  for_each_index(policy, instances, [=] DISC_HD(std::size_t a) {
    dec[a] = decide(static_cast<std::uint32_t>(a), st, cls, p);
  });
  for_each_index(policy, n, [=] DISC_HD(std::size_t i) {
    const std::uint32_t s = slot_of(inst, i, width, st, dec);
    sl[i] = s;
    if (s != no_slot) atomic_fetch_add(ar[s], 1u);
  });
  return r;
}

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
  const std::uint32_t* ar = sa.area.data();
  const instance_decision* dec = sa.decisions.data();
  std::uint32_t* kp = keep.data();
  const std::uint32_t min_area = p.min_area;
  for_each_index(policy, ns, [=] DISC_HD(std::size_t s) { kp[s] = ar[s] >= min_area ? 1u : 0u; });
  exclusive_scan(policy, keep, index, 0u);
  simulated_masks<M> out;
  out.count = reduce(policy, keep, 0u);
  out.width = width, out.height = height;
  out.labels = buffer<std::int32_t, M>(policy, n);
  out.confidence = buffer<float, M>(policy, out.count);
  out.source_instance = buffer<std::uint32_t, M>(policy, out.count);
  buffer<std::uint8_t, M> mode(policy, out.count);
  buffer<std::int32_t, M> pre(policy, n);
  const std::uint32_t* ix = index.data();
  float* conf = out.confidence.data();
  std::uint32_t* src = out.source_instance.data();
  std::uint8_t* md = mode.data();
  for_each_index(policy, ns, [=] DISC_HD(std::size_t s) {
    if (kp[s] == 0) return;
    const std::uint32_t m = ix[s], a = static_cast<std::uint32_t>(s / slots_per_instance);
    conf[m] = slot_confidence(static_cast<std::uint32_t>(s), ar[s], dec[a].parts > 1, p);
    src[m] = a;
    md[m] = static_cast<std::uint8_t>(morph_mode(static_cast<std::uint32_t>(s), p));
  });
  const std::uint32_t* sl = sa.slots.data();
  std::int32_t* pr = pre.data();
  for_each_index(policy, n, [=] DISC_HD(std::size_t i) {
    const std::uint32_t s = sl[i];
    pr[i] = s != no_slot && kp[s] != 0 ? static_cast<std::int32_t>(ix[s] + 1) : 0;
  });
  std::int32_t* lb = out.labels.data();
  const int radius = p.morph_radius;
  for_each_index(policy, n, [=] DISC_HD(std::size_t i) {
    lb[i] = radius > 0 ? morph_pixel(pr, i, width, height, md, radius) : pr[i];
  });
  return out;
}

namespace detail {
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
  const std::uint32_t* inst = instance.data();
  patch_mix* mx = mixes.data();
  float* out = g.features.data();
  for_each_index(policy, patches,
                 [=] DISC_HD(std::size_t q) { mx[q] = patch_weights(q, inst, mp); });
  for_each_index(policy, patches * channels, [=] DISC_HD(std::size_t e) {
    const std::size_t q = e / channels;
    out[e] = mixed_value(mx[q], q, static_cast<std::uint32_t>(e % channels), table, mp);
  });
  for_each_index(policy, patches,
                 [=] DISC_HD(std::size_t q) { normalise(out + q * channels, channels); });
  // The global embedding: the normalised sum of the patch features.
  float* glob = g.global_embedding.data();
  for_each_index(policy, channels, [=] DISC_HD(std::size_t c) {
    float s = 0;
    for (std::size_t q = 0; q < patches; ++q)
      s = add_rn(s, out[q * channels + c]);
    glob[c] = s;
  });
  for_each_index(policy, 1, [=] DISC_HD(std::size_t) { normalise(glob, channels); });
  return g;
}
}  // namespace detail

}  // namespace disc::sim

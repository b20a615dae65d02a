// disc::mapper: the DISC per-frame integration (paper, "Data Association and Scene
// Integration"). A frame goes through the front end, the segment features, the broad phase
// over instance boxes, the exact voxel overlap of segments and active instances, one union-find
// over every passing pair, and the updates of the instance map; all of it stays in the policy's
// memory, with only small counters read back.
#pragma once

#include <disc/features/distinctiveness.hpp>
#include <disc/features/fusion.hpp>
#include <disc/features/mask_pooling.hpp>
#include <disc/features/view_quality.hpp>
#include <disc/map/detail/apply.hpp>
#include <disc/map/detail/box_index.hpp>
#include <disc/map/detail/frame_features.hpp>
#include <disc/map/detail/prune.hpp>
#include <disc/map/detail/region.hpp>
#include <disc/map/frontend.hpp>
#include <disc/map/instance_map.hpp>
#include <disc/map/mapper_config.hpp>
#include <disc/map/relations.hpp>

#include <chrono>
#include <cstdint>
#include <string>

namespace disc {

/// disc::mapper over policy P; DINO descriptors fuse by DinoRule, CLIP features by ClipRule
/// (DISC: the best view quality wins). Move-only.
template <execution_policy P, fusion_rule DinoRule = count_weighted_mean,
          fusion_rule ClipRule = keep_best_quality>
class mapper {
 public:
  using memory_space = memory_space_t<P>;

  /// An empty map. Throws disc::error for an invalid configuration (naming the setting) or zero
  /// channels.
  mapper(P policy, mapper_config config, std::uint32_t dino_channels, std::uint32_t clip_channels)
      : policy_(policy),
        config_(config),
        map_(policy, config.frontend.voxel_size, dino_channels, clip_channels),
        index_(policy),
        relations_(policy) {
    validate(config_);
  }

  /// Integrates one frame (see frame_input) and returns what happened. Throws disc::error for
  /// inputs that disagree with each other or the map (sizes, channels, NaN, poses), before the
  /// map changes.
  template <feature_scalar T>
  frame_stats integrate(const frame_input<T>& frame) {
    constexpr const char* where = "disc::mapper::integrate";
    auto checks = detail::validate_frame(policy_, frame, map_, where);
    frame_stats st;
    stage_clock clock(policy_, config_.time_stages);
    const auto fe = run_frontend(policy_, frame.camera, frame.depth, frame.camera_to_world,
                                 frame.masks, config_.frontend);
    st.masks = frame.masks.count;
    st.segments_kept = fe.filtered.kept_count;
    st.time.frontend_ms = clock.lap();
    const auto nodes = detail::frame_features(policy_, frame, fe, config_.min_segment_voxels,
                                              config_.quality, checks);
    const auto& seg = nodes.segments;
    const auto& feats = nodes.rows;
    st.segments_used = seg.count;
    st.time.features_ms = clock.lap();
    const auto cand =
        index_.candidates(policy_, map_.records(), seg.boxes.view(), config_.candidate_margin);
    const auto& pairs = cand.pairs;
    const auto& active = cand.instances;
    st.active = active.size();
    st.time.broad_phase_ms = clock.lap();
    const detail::node_voxels nv{active.view(),         map_.records(),   map_.heap(),
                                 map_.hits(),           seg.begin.view(), seg.voxel_count.view(),
                                 fe.voxels.keys.view(), seg.boxes.view()};
    buffer<std::uint64_t, memory_space> keys;
    buffer<std::uint32_t, memory_space> owners;
    const detail::region_pairs rp{pairs.view(), seg.boxes.view(), map_.records(), map_.heap(),
                                  map_.voxel_size()};
    detail::region_items(policy_, rp, nv, seg.voxels,
                         detail::region_coder::of(fe.voxel_lo, fe.voxel_hi), keys, owners);
    const auto ov = detail::overlap_pairs(policy_, keys, owners, nv.nodes());
    st.overlapping_pairs = ov.size;
    const detail::node_descriptors nd{active.view(), map_.dino().features(), feats.dino.view(),
                                      map_.dino().channels()};
    const auto comps = detail::unite_nodes(policy_, nv, nd, config_.rule(), ov);
    st.time.overlap_ms = clock.lap();
    // The first read that the map's changes need; the frame's value checks come back with it.
    const auto count = detail::count_plan(policy_, nv, comps);
    const auto [census, non_finite, bad_rows, global_sq] =
        read_each(policy_, count.census.view(), checks.non_finite.view(), checks.bad_rows.view(),
                  checks.global_sq.view());
    detail::frame_checks<memory_space>::require_none(non_finite, bad_rows, global_sq, where);
    const auto plan = detail::plan_frame(policy_, nv, comps, count, census,
                                         static_cast<std::uint32_t>(map_.size()));
    st.unions = plan.unions;
    st.new_instances = plan.new_instances;
    apply(plan, nv, feats, st, false, [&](view<const std::uint32_t> survivors) {
      index_.update(policy_, map_.records(), survivors);
    });
    st.time.update_ms = clock.lap();
    st.instances = map_.alive_count();
    st.voxels = map_.voxel_count();
    ++frames_;
    return st;
  }

  /// The paper's final post-processing: merges instances whose voxel overlap passes
  /// config.final_overlap in both directions (and the DINO gate), prunes the voxels seen fewer
  /// than config.min_voxel_hits times, then drops instances with fewer than config.min_voxels
  /// voxels (or none left) or config.min_observations observations. Integration may continue
  /// afterwards.
  finalize_stats finalize() {
    finalize_stats st;
    const auto active = map_.alive_ids(policy_);
    const detail::node_voxels nv{
        active.view(), map_.records(), map_.heap(), map_.hits(), {}, {}, {}, {}};
    buffer<std::uint64_t, memory_space> keys;
    buffer<std::uint32_t, memory_space> owners;
    detail::node_items(policy_, nv, keys, owners);
    const auto ov = detail::overlap_pairs(policy_, keys, owners, nv.nodes());
    const detail::node_descriptors nd{
        active.view(), map_.dino().features(), {}, map_.dino().channels()};
    detail::association_rule rule = config_.rule();
    rule.merge_overlap = config_.final_overlap;
    rule.merge_dino = config_.final_dino;
    rule.both_directions = true;
    const auto comps = detail::unite_nodes(policy_, nv, nd, rule, ov);
    const auto plan =
        detail::plan_frame(policy_, nv, comps, static_cast<std::uint32_t>(map_.size()));
    frame_stats fs;
    detail::box_index<memory_space> rebuilt(policy_);
    apply(plan, nv, detail::frame_feature_rows<memory_space>{}, fs, true,
          [&](view<const std::uint32_t>) {
            // Grows the heap in place (no compaction), so the saved state stays valid.
            st.pruned_voxels = detail::prune_weak_voxels(policy_, map_, config_.min_voxel_hits);
            const std::uint32_t min_voxels = config_.min_voxels > 0 ? config_.min_voxels : 1;
            st.dropped = detail::drop_small(policy_, map_, min_voxels, config_.min_observations);
            rebuilt.rebuild(policy_, map_.records());
          });
    index_ = std::move(rebuilt);
    st.merged = fs.merged;
    relations_.mark_all();  // drops and merges all over the map: recount once, when read
    st.instances = map_.alive_count();
    return st;
  }

  [[nodiscard]] const instance_map<memory_space>& map() const noexcept { return map_; }
  [[nodiscard]] const mapper_config& config() const noexcept { return config_; }
  [[nodiscard]] const P& policy() const noexcept { return policy_; }
  /// The relation layer: edges between alive instances that share voxels or touch, with counts,
  /// current with the map (equal to disc::adjacency(policy, map())). Only the edges of instances
  /// changed since the last call are recounted, against their neighbours, so the cost follows
  /// what changed; after finalize() or reset() the first call recounts the whole map.
  const instance_adjacency<memory_space>& relations() {
    relations_.refresh(policy_, map_, index_);
    return relations_.edges();
  }
  /// Frames integrated so far (the index the next frame gets).
  [[nodiscard]] std::uint32_t frames() const noexcept { return frames_; }

  /// Replaces the map (e.g. one loaded from a file); the broad phase is rebuilt. Ids without a
  /// colour row (a map built by hand) get one, unobserved.
  void reset(instance_map<memory_space> map, std::uint32_t frames) {
    map_ = std::move(map);
    frames_ = frames;
    if (const std::size_t missing = map_.size() - map_.colour().size(); missing > 0) {
      buffer<float, memory_space> rows(policy_, missing * 3), weights(policy_, missing);
      fill(policy_, rows, 0.0f);
      fill(policy_, weights, 0.0f);
      map_.colour_storage().append(policy_, rows, weights);
    }
    index_ = detail::box_index<memory_space>(policy_);
    index_.rebuild(policy_, map_.records());
    relations_.mark_all();
  }

 private:
  /// Wall-clock time per stage; synchronises only when timing is on.
  struct stage_clock {
    const P& policy;
    bool on;
    std::chrono::steady_clock::time_point t = std::chrono::steady_clock::now();
    stage_clock(const P& p, bool enabled) : policy(p), on(enabled) {}
    double lap() {
      if (!on) return 0;
      policy.synchronize();
      const auto now = std::chrono::steady_clock::now();
      const double ms = std::chrono::duration<double, std::milli>(now - t).count();
      t = now;
      return ms;
    }
  };

  // Strong exception safety: everything that allocates and may fail comes before the first write,
  // or is undone from a saved state (the records and bank rows of the ids the plan touches, or
  // of every id with save_all, and the counters), so a failed call leaves the map as it was.
  // `then(survivors)` runs inside the transaction, after the plan's writes.
  template <class Then>
  void apply(const detail::frame_plan<memory_space>& plan, const detail::node_voxels& old,
             const detail::frame_feature_rows<memory_space>& feats, frame_stats& st, bool save_all,
             Then then) {
    const bool changes = plan.nodes.size() > 0;
    if (!changes && !save_all) return;
    const auto first_new = static_cast<std::uint32_t>(map_.size());
    const std::size_t grown = map_.size() + plan.new_instances;
    detail::component_voxels<memory_space> cv;
    buffer<std::uint32_t, memory_space> touched(policy_, 0);
    if (changes) {
      cv = detail::gather_component_voxels(policy_, old, plan, first_new, map_.voxel_size());
      touched = detail::touched_ids(policy_, old, plan, plan.survivors.view());
      map_.dino_storage().reserve(policy_, grown);
      map_.clip_storage().reserve(policy_, grown);
      map_.colour_storage().reserve(policy_, grown);
      map_.reserve_more(policy_, plan.new_instances, cv.keys.size());  // may move records, heap
      relations_.reserve(policy_, grown);
      st.associated = plan.associated;
    }
    detail::node_voxels nv = old;
    nv.records = map_.records();
    nv.heap = map_.heap();
    nv.hits = map_.hits();
    buffer<std::uint32_t, memory_space> every(policy_, save_all ? map_.size() : 0);
    sequence(policy_, every, 0u);
    // The touched ids are sorted and end with the plan's new ids: the rest exist.
    const auto saved = map_.save_state(
        policy_, unchecked,
        save_all ? every.view() : touched.view().first(touched.size() - plan.new_instances));
    try {
      if (changes) {
        st.merged = detail::apply_geometry(policy_, map_, nv, plan, cv, frames_);
        detail::apply_features(policy_, map_, nv, plan, feats.rows(), DinoRule{}, ClipRule{});
      }
      then(plan.survivors.view());
    } catch (...) {
      map_.restore_state(policy_, saved);
      throw;
    }
    if (changes) relations_.mark(policy_, touched.view(), map_.size());  // allocates nothing
  }

  P policy_;
  mapper_config config_;
  instance_map<memory_space> map_;
  detail::box_index<memory_space> index_;
  relation_layer<memory_space> relations_;
  std::uint32_t frames_ = 0;
};

}  // namespace disc

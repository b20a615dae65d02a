// Applies a frame plan to the instance map: each changed component's voxel union (with its hit
// counts) is written once at the end of the heap, survivors' records are rebuilt from their
// members, merged instances point to their survivor, and the feature banks append, fuse and merge.
#pragma once

#include <disc/core.hpp>
#include <disc/core/detail/csr.hpp>
#include <disc/core/detail/sorted_search.hpp>
#include <disc/core/fused.hpp>
#include <disc/features/feature_bank.hpp>
#include <disc/features/fusion.hpp>
#include <disc/map/detail/component_voxels.hpp>
#include <disc/map/detail/plan.hpp>
#include <disc/map/instance_map.hpp>

#include <cstdint>
#include <utility>

namespace disc::detail {

/// Adds changed node nodes[j] to its survivor's (at rank p in `survivors`) observation sum and
/// first and last frames: an instance's from its old record, a segment's as one in `frame`.
struct add_member_totals {
  node_voxels nv;
  view<const std::uint32_t> survivors;
  view<const std::uint32_t> nodes;
  view<const std::uint32_t> survivor;
  std::uint32_t frame;
  view<std::uint32_t> obs;
  view<std::uint32_t> first;
  view<std::uint32_t> last;
  DISC_HD void operator()(std::size_t j) const {
    const std::uint32_t p = lower_index(survivors, survivor[j]);
    const std::uint32_t n = nodes[j];
    if (nv.is_instance(n)) {
      const instance_record& r = nv.records[nv.active[n]];
      atomic_fetch_add(obs[p], r.observations);
      atomic_fetch_min(first[p], r.first_frame);
      atomic_fetch_max(last[p], r.last_frame);
    } else {
      atomic_fetch_add(obs[p], 1u);
      atomic_fetch_min(first[p], frame);
      atomic_fetch_max(last[p], frame);
    }
  }
};

/// Survivors' observation sums and first and last frames from their members' old records
/// (a segment counts as one observation in `frame`).
template <class P, class M>
void member_totals(const P& policy, const node_voxels& nv, const frame_plan<M>& plan,
                   view<const std::uint32_t> survivors, std::uint32_t frame,
                   view<std::uint32_t> obs, view<std::uint32_t> first, view<std::uint32_t> last) {
  for_each_indices(policy, fill_loop(obs, 0u), fill_loop(first, ~0u), fill_loop(last, 0u));
  for_each_index(policy, plan.nodes.size(),
                 add_member_totals{nv, survivors, plan.nodes.view(), plan.survivor.view(), frame,
                                   obs, first, last});
}

/// Writes component voxel i and its hits to heap slot fresh + i.
struct write_component_voxel {
  view<voxel_key> heap;
  view<std::uint16_t> hits;
  view<const std::uint64_t> keys;
  view<const std::uint16_t> key_hits;
  std::size_t fresh;
  DISC_HD void operator()(std::size_t i) const {
    heap[fresh + i] = voxel_key{keys[i]};
    hits[fresh + i] = key_hits[i];
  }
};

/// Rebuilds the record of survivor p (id survivors[p]) from its component: its voxels (from heap
/// slot fresh + start[p]), box, observations and frames; alive, its own parent.
struct rebuild_survivor_record {
  view<instance_record> rec;
  view<const std::uint32_t> survivors;
  view<const aabb<float>> boxes;
  view<const std::uint32_t> start;
  view<std::uint32_t> obs;
  view<std::uint32_t> first;
  view<std::uint32_t> last;
  std::size_t fresh;
  DISC_HD void operator()(std::size_t p) const {
    instance_record& x = rec[survivors[p]];
    x.voxel_begin = static_cast<std::uint32_t>(fresh + start[p]);
    x.voxel_count = start[p + 1] - start[p];
    x.box = boxes[p];
    x.observations = obs[p];
    x.first_frame = first[p];
    x.last_frame = last[p];
    x.parent = survivors[p];
    x.alive = 1;
  }
};

/// Marks changed node nodes[j], when an instance merged into another, dead with that survivor
/// as its parent.
struct retire_merged_instance {
  view<const std::uint32_t> active;
  view<const std::uint32_t> nodes;
  view<const std::uint32_t> survivor;
  view<instance_record> rec;
  DISC_HD void operator()(std::size_t j) const {
    if (nodes[j] >= active.size() || active[nodes[j]] == survivor[j]) return;
    instance_record& x = rec[active[nodes[j]]];
    x.alive = 0;
    x.parent = survivor[j];
  }
};

/// Writes the component voxels into the heap and rebuilds the survivors' records; merged
/// instances point to their survivor. Returns the number of instances merged away.
template <class P, class M>
std::size_t apply_geometry(const P& policy, instance_map<M>& map, const node_voxels& nv,
                           const frame_plan<M>& plan, const component_voxels<M>& cv,
                           std::uint32_t frame) {
  const std::size_t r = plan.survivors.size(), u = cv.keys.size();
  buffer<std::uint32_t, M> obs(policy, r), first(policy, r), last(policy, r);
  member_totals(policy, nv, plan, plan.survivors.view(), frame, obs.view(), first.view(),
                last.view());
  auto cn = plan.nodes.view();
  auto sv = plan.survivor.view();
  const std::size_t old_voxels = plan.old_voxels;
  const std::size_t merged = plan.merged_at.size();
  map.reserve_more(policy, plan.new_instances, u);  // may compact or move (a no-op when the
  // caller reserved first, as disc::mapper does): nv is stale after it
  // Past heap_used only: a failed transaction resets heap_used and these become garbage.
  const std::size_t fresh = map.heap_used();
  auto rec = map.records_storage();
  // Independent: the heap past `fresh`, the survivors' records, the merged instances' records.
  for_each_indices(
      policy,
      index_loop{u, write_component_voxel{map.heap_storage(), map.hits_storage(), cv.keys.view(),
                                          cv.hits.view(), fresh}},
      index_loop{
          r, rebuild_survivor_record{rec, plan.survivors.view(), cv.boxes.view(), cv.start.view(),
                                     obs.view(), first.view(), last.view(), fresh}},
      index_loop{plan.nodes.size(), retire_merged_instance{nv.active, cn, sv, rec}});
  map.commit(map.size() + plan.new_instances, fresh + u,
             map.alive_count() + plan.new_instances - merged, map.voxel_count() - old_voxels + u);
  return merged;
}

/// The frame's segment features: rows per segment node (DINO descriptor, CLIP feature, mean
/// colour), the CLIP view quality and the colour's pixel weight.
struct segment_features {
  view<const float> dino;           ///< segment nodes x dino channels
  view<const float> clip;           ///< segment nodes x clip channels
  view<const float> quality;        ///< per segment node
  view<const float> colour;         ///< segment nodes x 3, or empty
  view<const float> colour_weight;  ///< per segment node (0: no colour), or empty
};

/// Which nodes a plan feeds to the banks: segments founding new instances, segments joining an
/// instance (with their survivors), and instances merged away (with theirs).
template <memory_space M>
struct bank_updates {
  view<const std::uint32_t> new_roots;
  buffer<std::uint32_t, M> fused, fused_into, merged, merged_into;
  target_groups<M> fused_groups, merged_groups;  // of fused_into and merged_into, for every bank
};

/// ids[i] = the instance id of changed node nodes[at[i]].
struct instance_id_at {
  view<std::uint32_t> ids;
  view<const std::uint32_t> active;
  view<const std::uint32_t> nodes;
  view<const std::uint32_t> at;
  DISC_HD void operator()(std::size_t i) const { ids[i] = active[nodes[at[i]]]; }
};

/// The ids a plan changes: its survivors (new ids included) and the instances merged away;
/// sorted. Unique without a pass: a merged instance belongs to one component and is not its
/// survivor, and survivors are unique.
template <class P, class M>
buffer<std::uint32_t, M> touched_ids(const P& policy, const node_voxels& nv,
                                     const frame_plan<M>& plan,
                                     view<const std::uint32_t> survivors) {
  const std::size_t nm = plan.merged_at.size();
  const std::size_t r = survivors.size();
  buffer<std::uint32_t, M> ids(policy, r + nm);
  for_each_indices(policy, copy_loop(survivors, ids.view().first(r)),
                   index_loop{nm, instance_id_at{ids.view().subview(r, nm), nv.active,
                                                 plan.nodes.view(), plan.merged_at.view()}});
  sort_bits(policy, ids, plan.id_bits());
  return ids;
}

/// Whether changed node nodes[j] is a segment (not below a) that does not found a new instance
/// (is not among the sorted new_roots).
struct is_fused_segment {
  view<const std::uint32_t> nodes;
  std::uint32_t a;
  view<const std::uint32_t> new_roots;
  DISC_HD bool operator()(std::uint32_t j) const {
    const std::uint32_t n = nodes[j];
    return n >= a
           && !(lower_index(new_roots, n) < new_roots.size()
                && new_roots[lower_index(new_roots, n)] == n);
  }
};

template <class P, class M>
bank_updates<M> plan_bank_updates(const P& policy, const node_voxels& nv,
                                  const frame_plan<M>& plan) {
  const std::uint32_t a = static_cast<std::uint32_t>(nv.active.size());
  auto cn = plan.nodes.view();
  auto nr = plan.new_roots.view();
  bank_updates<M> u{nr, {}, {}, {}, {}, {}, {}};
  // Segments that joined an existing instance or a new one they do not found: every segment
  // node is changed, and the new roots are segment nodes, so their number is known.
  const std::size_t nf = nv.nodes() - a - plan.new_instances;
  const std::size_t nm = plan.merged_at.size();
  buffer<std::uint32_t, M> pick(policy, nf);
  detail::select_indices_known(policy, plan.nodes.size(), pick, is_fused_segment{cn, a, nr});
  const view<const std::uint32_t> fv = pick.view(), mv = plan.merged_at.view();
  u.fused = buffer<std::uint32_t, M>(policy, nf);
  u.fused_into = buffer<std::uint32_t, M>(policy, nf);
  u.merged = buffer<std::uint32_t, M>(policy, nm);
  u.merged_into = buffer<std::uint32_t, M>(policy, nm);
  for_each_indices(policy, gather_loop(fv, plan.nodes, u.fused),
                   gather_loop(fv, plan.survivor, u.fused_into),
                   index_loop{nm, instance_id_at{u.merged.view(), nv.active, cn, mv}},
                   gather_loop(mv, plan.survivor, u.merged_into));
  // The plan's census counted the distinct survivors of both lists: nothing waits here.
  if (nf > 0) u.fused_groups = segment_by_target(policy, u.fused_into.view(), plan.fused_targets);
  if (nm > 0)
    u.merged_groups = segment_by_target(policy, u.merged_into.view(), plan.merged_targets);
  return u;
}

/// Element i of the rows (c per node) of segment nodes `nodes`, from `rows`, which start at the
/// first segment node a.
struct segment_row_element {
  view<float> out;
  view<const float> rows;
  view<const std::uint32_t> nodes;
  std::uint32_t a;
  std::size_t c;
  DISC_HD void operator()(std::size_t i) const {
    out[i] = rows[std::size_t{nodes[i / c] - a} * c + i % c];
  }
};

/// out[i] = the weight of segment node nodes[i] in `quality`, which starts at segment node a.
struct segment_weight {
  view<float> out;
  view<const float> quality;
  view<const std::uint32_t> nodes;
  std::uint32_t a;
  DISC_HD void operator()(std::size_t i) const { out[i] = quality[nodes[i] - a]; }
};

/// Applies the plan to one bank: per segment node its row of `rows` (c per node) and weight of
/// `quality`, both indexed from the first segment node `a`.
template <class P, class M, class Rule>
void update_bank(const P& policy, feature_bank<M>& bank, Rule rule, const bank_updates<M>& u,
                 std::uint32_t a, view<const float> rows, view<const float> quality) {
  const std::size_t c = bank.channels();
  // Per segment node: its row and its weight, gathered in one launch.
  auto rows_of = [&](view<const std::uint32_t> nodes) {
    std::pair<buffer<float, M>, buffer<float, M>> out{buffer<float, M>(policy, nodes.size() * c),
                                                      buffer<float, M>(policy, nodes.size())};
    for_each_indices(
        policy,
        index_loop{nodes.size() * c, segment_row_element{out.first.view(), rows, nodes, a, c}},
        index_loop{nodes.size(), segment_weight{out.second.view(), quality, nodes, a}});
    return out;
  };
  // The rows come from checked frame grids, and the plan's ids are below the bank size and
  // merge each instance once into a survivor that is no source: the bank's scans would only
  // repeat that (at a stream synchronisation each on CUDA).
  if (!u.new_roots.empty()) {
    auto [r, q] = rows_of(u.new_roots);
    bank.append(policy, unchecked, r, q);
  }
  if (u.fused.size() > 0) {
    auto [r, q] = rows_of(u.fused.view());
    bank.fuse(policy, unchecked, rule, u.fused_groups, r, q);
  }
  if (u.merged.size() > 0) bank.merge(policy, unchecked, rule, u.merged, u.merged_groups);
}

/// Appends the new instances' first observations, fuses the other segments into their
/// survivors and merges absorbed instances, in every bank; colours fuse by pixel weight.
template <class P, class M, class DinoRule, class ClipRule>
void apply_features(const P& policy, instance_map<M>& map, const node_voxels& nv,
                    const frame_plan<M>& plan, const segment_features& sf, DinoRule dino_rule,
                    ClipRule clip_rule) {
  const std::uint32_t a = static_cast<std::uint32_t>(nv.active.size());
  const auto u = plan_bank_updates(policy, nv, plan);
  update_bank(policy, map.dino_storage(), dino_rule, u, a, sf.dino, sf.quality);
  update_bank(policy, map.clip_storage(), clip_rule, u, a, sf.clip, sf.quality);
  update_bank(policy, map.colour_storage(), quality_weighted_mean{}, u, a, sf.colour,
              sf.colour_weight);
}

}  // namespace disc::detail

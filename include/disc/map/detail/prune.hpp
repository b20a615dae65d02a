// finalize()'s pruning of weakly observed voxels: with depth noise and mask boundary errors an
// instance collects voxels that one view saw (noise, wall voxels bled in at its mask's edge) and
// grows thicker than its object. A voxel that fewer than `min_hits` of its instance's
// observations contained goes; an instance observed fewer times is left alone, since none of
// its voxels could pass. Like any change, a pruned instance's kept voxels are written as a new
// range at the end of the heap, so the transaction around finalize undoes it by resetting
// heap_used and the records.
#pragma once

#include <disc/core.hpp>
#include <disc/core/detail/csr.hpp>
#include <disc/map/detail/component_voxels.hpp>
#include <disc/map/instance_map.hpp>

#include <cstdint>

namespace disc::detail {

/// The voxels of the instances that lose some, in heap order (ascending id, then voxel): each
/// one's heap position and id, with the voxels each id loses.
template <memory_space M>
struct pruning {
  buffer<std::uint32_t, M> offsets;  ///< per id + 1: its voxels among the checked ones
  buffer<std::uint32_t, M> weak;     ///< per id: voxels below the threshold
  buffer<std::uint32_t, M> kept;     ///< checked positions kept, ascending
  buffer<std::uint32_t, M> source;   ///< per kept voxel: its heap position
  buffer<std::uint32_t, M> owner;    ///< per kept voxel: its id
  std::size_t removed = 0;
};

/// The voxels of instance i that pruning checks: all of an alive one observed at least min_hits
/// times, else none.
struct checked_voxel_count {
  view<const instance_record> rec;
  std::uint16_t min_hits;
  DISC_HD std::uint32_t operator()(std::size_t i) const {
    return rec[i].alive && rec[i].observations >= min_hits ? rec[i].voxel_count : 0u;
  }
};

/// Counts checked voxel k of instance i in weak[i] when fewer than min_hits observations hit it.
struct count_weak_voxel {
  view<const instance_record> rec;
  view<const std::uint16_t> hits;
  std::uint16_t min_hits;
  view<std::uint32_t> weak;
  DISC_HD void operator()(std::uint32_t i, std::uint32_t k, std::size_t) const {
    if (hits[rec[i].voxel_begin + k] < min_hits) atomic_fetch_add(weak[i], 1u);
  }
};

/// The weak voxels of instance i, as a count.
struct weak_voxel_count {
  view<std::uint32_t> weak;
  DISC_HD std::size_t operator()(std::size_t i) const { return weak[i]; }
};

/// Whether checked voxel t (CSR `offsets` by instance) is kept: its instance loses some voxels
/// and this one has at least min_hits hits.
struct is_kept_checked_voxel {
  view<const instance_record> rec;
  view<const std::uint16_t> hits;
  std::uint16_t min_hits;
  view<std::uint32_t> weak;
  view<const std::uint32_t> offsets;
  DISC_HD bool operator()(std::uint32_t t) const {
    const std::uint32_t i = segment_of(offsets, t);
    return weak[i] > 0 && hits[rec[i].voxel_begin + (t - offsets[i])] >= min_hits;
  }
};

/// The owner and heap position of kept voxel q (checked position kept[q]).
struct kept_voxel_source {
  view<const instance_record> rec;
  view<const std::uint32_t> offsets;
  view<std::uint32_t> kept;
  view<std::uint32_t> source;
  view<std::uint32_t> owner;
  DISC_HD void operator()(std::size_t q) const {
    const std::uint32_t i = segment_of(offsets, kept[q]);
    owner[q] = i;
    source[q] = rec[i].voxel_begin + (kept[q] - offsets[i]);
  }
};

/// Finds what pruning removes and keeps; changes nothing.
template <class P, class M = memory_space_t<P>>
pruning<M> plan_pruning(const P& policy, const instance_map<M>& map, std::uint16_t min_hits) {
  const std::size_t n = map.size();
  const auto rec = map.records();
  const auto hits = map.hits();
  pruning<M> out{
      buffer<std::uint32_t, M>(policy, n + 1), buffer<std::uint32_t, M>(policy, n), {}, {}, {}, 0};
  const std::size_t checked =
      range_offsets(policy, n, checked_voxel_count{rec, min_hits}, out.offsets.view());
  fill(policy, out.weak, 0u);
  auto wk = out.weak.view();
  const view<const std::uint32_t> off = out.offsets.view();
  for_each_range_element(policy, off, checked, count_weak_voxel{rec, hits, min_hits, wk});
  out.removed = transform_reduce(policy, n, weak_voxel_count{wk}, std::size_t{0}, plus{});
  out.kept = buffer<std::uint32_t, M>(policy, out.removed > 0 ? checked : 0);
  const std::size_t k = select_indices(policy, out.kept.size(), out.kept,
                                       is_kept_checked_voxel{rec, hits, min_hits, wk, off});
  out.kept.resize(policy, k);
  out.source = buffer<std::uint32_t, M>(policy, k);
  out.owner = buffer<std::uint32_t, M>(policy, k);
  for_each_index(policy, k,
                 kept_voxel_source{rec, off, out.kept.view(), out.source.view(), out.owner.view()});
  return out;
}

/// Per id that keeps voxels, the box of the kept ones: (ids ascending, boxes, count).
template <memory_space M>
struct kept_boxes {
  buffer<std::uint32_t, M> ids;
  buffer<aabb<float>, M> boxes;
  std::size_t size = 0;
};

/// cubes[q] = the cube of kept voxel q (heap position source[q]).
struct kept_voxel_cube {
  view<aabb<float>> cubes;
  view<const std::uint32_t> source;
  view<const voxel_key> heap;
  float voxel_size;
  DISC_HD void operator()(std::size_t q) const {
    cubes[q] = voxel_cube(heap[source[q]], voxel_size);
  }
};

template <class P, class M = memory_space_t<P>>
kept_boxes<M> boxes_of_kept(const P& policy, const instance_map<M>& map, const pruning<M>& pr) {
  const std::size_t k = pr.source.size();
  buffer<aabb<float>, M> cubes(policy, k);
  for_each_index(policy, k,
                 kept_voxel_cube{cubes.view(), pr.source.view(), map.heap(), map.voxel_size()});
  kept_boxes<M> out{buffer<std::uint32_t, M>(policy, k), buffer<aabb<float>, M>(policy, k), 0};
  out.size = reduce_by_key(policy, pr.owner, cubes, out.ids, out.boxes, box_union{});
  return out;
}

/// Copies kept voxel q (heap position source[q]) and its hits to heap slot fresh + q.
struct copy_kept_voxel {
  view<voxel_key> heap;
  view<std::uint16_t> hits;
  view<const std::uint32_t> source;
  std::size_t fresh;
  DISC_HD void operator()(std::size_t q) const {
    heap[fresh + q] = heap[source[q]];
    hits[fresh + q] = hits[source[q]];
  }
};

/// Points pruned record i (one with weak voxels) at its kept voxels, from heap slot fresh on,
/// with the box of the kept voxels (empty when none is kept).
struct shrink_pruned_record {
  view<instance_record> rec;
  view<const std::uint32_t> weak;
  view<const std::uint32_t> offsets;
  view<const std::uint32_t> kept;
  view<const std::uint32_t> ids;
  view<const aabb<float>> boxes;
  std::size_t fresh;
  DISC_HD void operator()(std::size_t i) const {
    if (weak[i] == 0) return;
    const std::uint32_t at = lower_index(ids, static_cast<std::uint32_t>(i));
    rec[i].voxel_begin = static_cast<std::uint32_t>(fresh + lower_index(kept, offsets[i]));
    rec[i].voxel_count -= weak[i];
    rec[i].box = at < ids.size() && ids[at] == i ? boxes[at] : aabb<float>::empty();
  }
};

/// Removes the voxels with fewer than `min_hits` hits from every alive instance observed at least
/// `min_hits` times (boxes recomputed from the kept voxels; an instance may be left with none)
/// and returns how many went. min_hits <= 1 removes nothing. Every allocation but the heap's
/// in-place growth comes before the first write.
template <class P, class M = memory_space_t<P>>
std::size_t prune_weak_voxels(const P& policy, instance_map<M>& map, std::uint16_t min_hits) {
  if (min_hits <= 1 || map.alive_count() == 0) return 0;
  const auto pr = plan_pruning(policy, map, min_hits);
  if (pr.removed == 0) return 0;
  const auto kb = boxes_of_kept(policy, map, pr);
  const std::size_t k = pr.source.size(), fresh = map.heap_used();
  map.reserve_in_place(policy, 0, k);  // positions stay: the heap may move, its content not
  for_each_index(policy, k,
                 copy_kept_voxel{map.heap_storage(), map.hits_storage(), pr.source.view(), fresh});
  for_each_index(
      policy, map.size(),
      shrink_pruned_record{map.records_storage(), pr.weak.view(), pr.offsets.view(), pr.kept.view(),
                           kb.ids.view().first(kb.size), kb.boxes.view(), fresh});
  map.commit(map.size(), fresh + k, map.alive_count(), map.voxel_count() - pr.removed);
  return pr.removed;
}

}  // namespace disc::detail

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

/// Finds what pruning removes and keeps; changes nothing.
template <class P, class M = memory_space_t<P>>
pruning<M> plan_pruning(const P& policy, const instance_map<M>& map, std::uint16_t min_hits) {
  const std::size_t n = map.size();
  const auto rec = map.records();
  const auto hits = map.hits();
  pruning<M> out{
      buffer<std::uint32_t, M>(policy, n + 1), buffer<std::uint32_t, M>(policy, n), {}, {}, {}, 0};
  const std::size_t checked = range_offsets(
      policy, n,
      [=] DISC_HD(std::size_t i) {
        return rec[i].alive && rec[i].observations >= min_hits ? rec[i].voxel_count : 0u;
      },
      out.offsets.view());
  fill(policy, out.weak, 0u);
  auto wk = out.weak.view();
  const view<const std::uint32_t> off = out.offsets.view();
  for_each_range_element(policy, off, checked,
                         [=] DISC_HD(std::uint32_t i, std::uint32_t k, std::size_t) {
                           if (hits[rec[i].voxel_begin + k] < min_hits) atomic_fetch_add(wk[i], 1u);
                         });
  out.removed = transform_reduce(
      policy, n, [=] DISC_HD(std::size_t i) -> std::size_t { return wk[i]; }, std::size_t{0},
      plus{});
  out.kept = buffer<std::uint32_t, M>(policy, out.removed > 0 ? checked : 0);
  const std::size_t k =
      select_indices(policy, out.kept.size(), out.kept, [=] DISC_HD(std::uint32_t t) {
        const std::uint32_t i = segment_of(off, t);
        return wk[i] > 0 && hits[rec[i].voxel_begin + (t - off[i])] >= min_hits;
      });
  out.kept.resize(policy, k);
  out.source = buffer<std::uint32_t, M>(policy, k);
  out.owner = buffer<std::uint32_t, M>(policy, k);
  auto kv = out.kept.view();
  auto sv = out.source.view();
  auto ov = out.owner.view();
  for_each_index(policy, k, [=] DISC_HD(std::size_t q) {
    const std::uint32_t i = segment_of(off, kv[q]);
    ov[q] = i;
    sv[q] = rec[i].voxel_begin + (kv[q] - off[i]);
  });
  return out;
}

/// Per id that keeps voxels, the box of the kept ones: (ids ascending, boxes, count).
template <memory_space M>
struct kept_boxes {
  buffer<std::uint32_t, M> ids;
  buffer<aabb<float>, M> boxes;
  std::size_t size = 0;
};

template <class P, class M = memory_space_t<P>>
kept_boxes<M> boxes_of_kept(const P& policy, const instance_map<M>& map, const pruning<M>& pr) {
  const std::size_t k = pr.source.size();
  buffer<aabb<float>, M> cubes(policy, k);
  auto cb = cubes.view();
  auto sv = pr.source.view();
  const auto heap = map.heap();
  const float s = map.voxel_size();
  for_each_index(policy, k, [=] DISC_HD(std::size_t q) { cb[q] = voxel_cube(heap[sv[q]], s); });
  kept_boxes<M> out{buffer<std::uint32_t, M>(policy, k), buffer<aabb<float>, M>(policy, k), 0};
  out.size = reduce_by_key(policy, pr.owner, cubes, out.ids, out.boxes, box_union{});
  return out;
}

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
  auto heap = map.heap_storage();
  auto hits = map.hits_storage();
  auto sv = pr.source.view();
  for_each_index(policy, k, [=] DISC_HD(std::size_t q) {
    heap[fresh + q] = heap[sv[q]];
    hits[fresh + q] = hits[sv[q]];
  });
  auto rec = map.records_storage();
  auto wk = pr.weak.view();
  auto off = pr.offsets.view();
  auto kv = pr.kept.view();
  const view<const std::uint32_t> ids = kb.ids.view().first(kb.size);
  auto bx = kb.boxes.view();
  for_each_index(policy, map.size(), [=] DISC_HD(std::size_t i) {
    if (wk[i] == 0) return;
    const std::uint32_t at = lower_index(ids, static_cast<std::uint32_t>(i));
    rec[i].voxel_begin = static_cast<std::uint32_t>(fresh + lower_index(kv, off[i]));
    rec[i].voxel_count -= wk[i];
    rec[i].box = at < ids.size() && ids[at] == i ? bx[at] : aabb<float>::empty();
  });
  map.commit(map.size(), fresh + k, map.alive_count(), map.voxel_count() - pr.removed);
  return pr.removed;
}

}  // namespace disc::detail

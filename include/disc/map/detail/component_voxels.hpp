// The new voxel set of every component a frame changes, built by merging rather than sorting: a
// component that keeps an existing instance (its survivor) starts from that instance's sorted
// voxels, the base, and only the other members' voxels (the frame's segments, and instances merged
// away) are sorted. Each base voxel then moves to its place by one binary search among the few
// new voxels, and each new voxel by one among the base's. A wall seen for the hundredth time thus
// costs a copy of its voxels, not a sort of them. Hit counts travel with the voxels: a voxel that
// several members hold gets the sum of theirs (a segment counts one), added to the base's count
// where the base holds it already; that one binary search into the base places both kinds.
#pragma once

#include <disc/core.hpp>
#include <disc/core/detail/csr.hpp>
#include <disc/core/detail/segmented_reduce.hpp>
#include <disc/core/detail/sorted_search.hpp>
#include <disc/map/detail/brought_voxels.hpp>
#include <disc/map/detail/plan.hpp>
#include <disc/map/instance_map.hpp>

#include <cstdint>

namespace disc::detail {

/// The union of two boxes, as a reduction operator.
struct box_union {
  DISC_HD aabb<float> operator()(const aabb<float>& a, const aabb<float>& b) const {
    return merge(a, b);
  }
};

/// The cube of a voxel.
DISC_HD inline aabb<float> voxel_cube(voxel_key k, float voxel_size) {
  const vec3f lo = k.corner(voxel_size);
  return {lo, lo + vec3f{voxel_size, voxel_size, voxel_size}};
}

/// The changed components' voxels, grouped by survivor (frame_plan::survivors), ascending within
/// each.
template <memory_space M>
struct component_voxels {
  buffer<std::uint64_t, M> keys;   ///< voxel key bits
  buffer<std::uint16_t, M> hits;   ///< per voxel: the observations that contained it
  buffer<aabb<float>, M> boxes;    ///< per survivor
  buffer<std::uint32_t, M> start;  ///< per survivor + 1: first voxel in keys
};

/// Per survivor: its base (the old record, or none for a new id) and its added voxels.
struct component_parts {
  view<const std::uint32_t> survivors;
  view<const std::uint32_t> added_start;  ///< per survivor + 1: its first added voxel
  view<const std::uint64_t> added_keys;   ///< ascending within a survivor
  view<const instance_record> rec;
  view<const voxel_key> heap;
  std::uint32_t first_new = 0;

  DISC_HD std::uint32_t base_size(std::size_t p) const {
    return survivors[p] < first_new ? rec[survivors[p]].voxel_count : 0u;
  }
  DISC_HD std::uint32_t base_begin(std::size_t p) const {
    return survivors[p] < first_new ? rec[survivors[p]].voxel_begin : 0u;
  }
  DISC_HD std::uint32_t added_count(std::size_t p) const {
    return added_start[p + 1] - added_start[p];
  }
};

/// The cube of added voxel i, as a reduction term.
struct added_cube_of {
  view<const std::uint64_t> keys;
  float voxel_size;
  DISC_HD aabb<float> operator()(std::size_t i) const {
    return voxel_cube(voxel_key{keys[i]}, voxel_size);
  }
};

/// boxes[p], the union of survivor p's added voxels' cubes, merged with its base box (a new id
/// has none), in place.
struct component_box {
  view<aabb<float>> boxes;
  component_parts cp;
  DISC_HD void operator()(std::size_t p) const {
    if (cp.base_size(p) > 0) boxes[p] = merge(cp.rec[cp.survivors[p]].box, boxes[p]);
  }
};

/// Per survivor: its base box (none for a new id) grown by the cubes of its added voxels (a
/// segmented reduction over each survivor's added range; nothing read back).
template <class P, class M = memory_space_t<P>>
buffer<aabb<float>, M> component_boxes(const P& policy, const component_parts& cp,
                                       float voxel_size) {
  const std::size_t r = cp.survivors.size();
  buffer<aabb<float>, M> boxes(policy, r);
  reduce_segments(policy, cp.added_start, added_cube_of{cp.added_keys, voxel_size}, boxes.view(),
                  aabb<float>::empty(), box_union{});
  for_each_index(policy, r, component_box{boxes.view(), cp});
  return boxes;
}

/// The base voxels of survivor p.
struct base_voxel_count {
  component_parts cp;
  DISC_HD std::uint32_t operator()(std::size_t p) const { return cp.base_size(p); }
};

/// Writes base voxel i of survivor p and its hits after the i before it and p's added voxels
/// below it (place_voxels).
struct place_base_voxel {
  component_parts cp;
  view<const std::uint16_t> hits;
  view<std::uint32_t> start;
  view<std::uint64_t> keys;
  view<std::uint16_t> out_hits;
  DISC_HD void operator()(std::uint32_t p, std::uint32_t i, std::size_t) const {
    const std::uint32_t k = cp.base_begin(p) + i;
    const auto added = cp.added_keys.subview(cp.added_start[p], cp.added_count(p));
    const std::size_t at = start[p] + i + lower_index(added, cp.heap[k].bits);
    keys[at] = cp.heap[k].bits;
    out_hits[at] = hits[k];
  }
};

/// Brought pair j after the base voxels below it (its rank) and its survivor's added pairs before
/// it: an added pair writes its key and hits, a repeat adds its hits onto the base voxel there.
struct place_brought_pair {
  component_parts cp;
  view<const std::uint64_t> pair_keys;
  view<const std::uint32_t> pair_surv;
  view<const std::uint16_t> pair_hits;
  view<const std::uint32_t> rank;
  view<const std::uint32_t> added;
  view<std::uint32_t> start;
  view<std::uint64_t> keys;
  view<std::uint16_t> out_hits;
  DISC_HD void operator()(std::size_t j) const {
    const std::uint32_t p = lower_index(cp.survivors, pair_surv[j]);
    const std::uint32_t q = lower_index(added, static_cast<std::uint32_t>(j));
    const std::size_t at = start[p] + rank[j] + (q - cp.added_start[p]);
    if (q < added.size() && added[q] == j) {
      keys[at] = pair_keys[j];
      out_hits[at] = pair_hits[j];
    } else {
      out_hits[at] = saturating_hits{}(out_hits[at], pair_hits[j]);
    }
  }
};

/// Writes the component voxels and their hits. Base voxel i of survivor p lands after the i
/// before it and p's added voxels below it; a brought pair after the base voxels below it (its
/// rank) and p's added pairs before it: an added pair writes its key and hits there, a repeat adds
/// its hits onto the base voxel already written there (pairs are unique: no write races).
template <class P, class M = memory_space_t<P>>
void place_voxels(const P& policy, const node_voxels& nv, const component_parts& cp,
                  const brought_voxels<M>& b, component_voxels<M>& out) {
  const std::size_t r = cp.survivors.size();
  auto ov = out.keys.view();
  auto oh = out.hits.view();
  auto st = out.start.view();
  buffer<std::uint32_t, M> base_offsets(policy, r + 1);
  const std::size_t bases = out.keys.size() - b.added.size();  // the rest are added voxels
  range_offsets_known(policy, r, base_voxel_count{cp}, base_offsets.view());
  for_each_range_element(policy, base_offsets.view(), bases,
                         place_base_voxel{cp, nv.hits, st, ov, oh});
  for_each_index(
      policy, b.pairs.keys.size(),
      place_brought_pair{cp, b.pairs.keys.view(), b.pairs.surv.view(), b.pairs.hits.view(),
                         b.base_rank.view(), b.added.view(), st, ov, oh});
}

/// The voxels of survivor p's component: its base's and its added ones.
struct component_voxel_count {
  component_parts cp;
  DISC_HD std::uint32_t operator()(std::size_t p) const {
    return cp.base_size(p) + cp.added_count(p);
  }
};

template <class P, class M = memory_space_t<P>>
component_voxels<M> gather_component_voxels(const P& policy, const node_voxels& nv,
                                            const frame_plan<M>& plan, std::uint32_t first_new,
                                            float voxel_size) {
  component_voxels<M> out;
  const auto b = bring_voxels(policy, nv, plan, first_new, plan.survivors.view(), voxel_size);
  const std::size_t r = plan.survivors.size();
  const component_parts cp{plan.survivors.view(),
                           b.added_start.view(),
                           b.added_keys.view(),
                           nv.records,
                           nv.heap,
                           first_new};
  out.start = buffer<std::uint32_t, M>(policy, r + 1);
  const std::size_t u = plan.base_voxels + b.added.size();
  range_offsets_known(policy, r, component_voxel_count{cp}, out.start.view());
  out.keys = buffer<std::uint64_t, M>(policy, u);
  out.hits = buffer<std::uint16_t, M>(policy, u);
  place_voxels(policy, nv, cp, b, out);
  out.boxes = component_boxes<P, M>(policy, cp, voxel_size);
  return out;
}

}  // namespace disc::detail

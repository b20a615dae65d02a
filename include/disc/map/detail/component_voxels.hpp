// The new voxel set of every component a frame changes, built by merging rather than sorting: a
// component that keeps an existing instance (its survivor) starts from that instance's sorted
// voxels, the base, and only the other members' voxels (the frame's segments, and instances merged
// away) are sorted. Each base voxel then moves to its place by one binary search among the few
// new voxels, and each new voxel by one among the base's. A wall seen for the hundredth time thus
// costs a copy of its voxels, not a sort of them.
#pragma once

#include <disc/core.hpp>
#include <disc/core/detail/csr.hpp>
#include <disc/core/detail/sorted_search.hpp>
#include <disc/map/detail/associate.hpp>
#include <disc/map/instance_map.hpp>

#include <cstdint>

namespace disc::detail {

/// The union of two boxes, as a reduction operator.
struct box_union {
  DISC_HD aabb<float> operator()(const aabb<float>& a, const aabb<float>& b) const {
    return merge(a, b);
  }
};

/// The changed components' voxels, grouped by survivor, ascending within each.
template <memory_space M>
struct component_voxels {
  buffer<std::uint64_t, M> keys;       ///< voxel key bits
  buffer<std::uint32_t, M> survivors;  ///< unique, ascending
  buffer<aabb<float>, M> boxes;        ///< per survivor
  buffer<std::uint32_t, M> start;      ///< per survivor + 1: first voxel in keys
};

/// Voxels that the changed nodes add to their survivors' bases: unique (survivor, voxel) pairs,
/// grouped by survivor and ascending, none already in the base. `first_new`: the first id a new
/// instance gets (ids below it have a base record).
template <class P, class M = memory_space_t<P>>
void added_voxels(const P& policy, const node_voxels& nv, const frame_plan<M>& plan,
                  std::uint32_t first_new, buffer<std::uint64_t, M>& keys,
                  buffer<std::uint32_t, M>& surv) {
  auto cn = plan.nodes.view();
  auto sv = plan.survivor.view();
  buffer<std::uint32_t, M> offsets(policy, plan.nodes.size() + 1);
  const std::size_t total = range_offsets(
      policy, plan.nodes.size(),
      [=] DISC_HD(std::size_t j) -> std::uint32_t {
        const bool base = nv.is_instance(cn[j]) && nv.active[cn[j]] == sv[j];
        return base ? 0u : nv.size(cn[j]);
      },
      offsets.view());
  buffer<std::uint64_t, M> k(policy, total);
  buffer<std::uint32_t, M> s(policy, total);
  auto kv = k.view();
  auto uv = s.view();
  for_each_range_element(policy, offsets.view(), total,
                         [=] DISC_HD(std::uint32_t j, std::uint32_t i, std::size_t t) {
                           kv[t] = nv.at(cn[j], i).bits;
                           uv[t] = sv[j];
                         });
  sort_by_key(policy, k, s);
  sort_by_key(policy, s, k);  // stable: voxels stay ascending within a survivor
  const auto rec = nv.records;
  const auto heap = nv.heap;
  buffer<std::uint32_t, M> keep(policy, total);
  const std::size_t u = select_indices(policy, total, keep, [=] DISC_HD(std::uint32_t j) {
    if (j > 0 && uv[j] == uv[j - 1] && kv[j] == kv[j - 1]) return false;
    if (uv[j] >= first_new) return true;
    const instance_record& r = rec[uv[j]];
    return sorted_find(heap.subview(r.voxel_begin, r.voxel_count), voxel_key{kv[j]})
           == r.voxel_count;
  });
  keys = buffer<std::uint64_t, M>(policy, u);
  surv = buffer<std::uint32_t, M>(policy, u);
  gather(policy, keep.view().first(u), k, keys);
  gather(policy, keep.view().first(u), s, surv);
}

/// Per survivor: its base (the old record, or none for a new id) and its added voxels.
struct component_parts {
  view<const std::uint32_t> survivors;
  view<const std::uint32_t> added_survivor;  ///< per added voxel, ascending
  view<const instance_record> rec;
  std::uint32_t first_new = 0;

  DISC_HD std::uint32_t base_size(std::size_t p) const {
    return survivors[p] < first_new ? rec[survivors[p]].voxel_count : 0u;
  }
  DISC_HD std::uint32_t added_begin(std::size_t p) const {
    return lower_index(added_survivor, survivors[p]);
  }
  DISC_HD std::uint32_t added_end(std::size_t p) const {
    return lower_index(added_survivor, survivors[p] + 1);
  }
};

/// The survivors of a plan (unique, ascending).
template <class P, class M = memory_space_t<P>>
buffer<std::uint32_t, M> survivors_of(const P& policy, const frame_plan<M>& plan) {
  buffer<std::uint32_t, M> s(policy, plan.survivor.size());
  copy(policy, plan.survivor.view(), s.view());
  sort(policy, s);
  s.resize(policy, unique(policy, s));
  return s;
}

/// Per survivor: its base box (none for a new id) grown by the cubes of its added voxels.
template <class P, class M = memory_space_t<P>>
buffer<aabb<float>, M> component_boxes(const P& policy, const component_parts& cp,
                                       const buffer<std::uint64_t, M>& added,
                                       const buffer<std::uint32_t, M>& added_surv,
                                       float voxel_size) {
  const std::size_t n = added.size(), r = cp.survivors.size();
  buffer<aabb<float>, M> cubes(policy, n);
  auto cb = cubes.view();
  auto av = added.view();
  for_each_index(policy, n, [=] DISC_HD(std::size_t i) {
    const vec3f lo = voxel_key{av[i]}.corner(voxel_size);
    cb[i] = {lo, lo + vec3f{voxel_size, voxel_size, voxel_size}};
  });
  buffer<std::uint32_t, M> groups(policy, n);
  buffer<aabb<float>, M> grown(policy, n);
  const std::size_t g = reduce_by_key(policy, added_surv, cubes, groups, grown, box_union{});
  buffer<aabb<float>, M> boxes(policy, r);
  auto bv = boxes.view();
  const view<const std::uint32_t> gv = groups.view().first(g);
  auto wv = grown.view();
  for_each_index(policy, r, [=] DISC_HD(std::size_t p) {
    aabb<float> b = cp.base_size(p) > 0 ? cp.rec[cp.survivors[p]].box : aabb<float>::empty();
    const std::uint32_t at = lower_index(gv, cp.survivors[p]);
    if (at < gv.size() && gv[at] == cp.survivors[p]) b = merge(b, wv[at]);
    bv[p] = b;
  });
  return boxes;
}

template <class P, class M = memory_space_t<P>>
component_voxels<M> gather_component_voxels(const P& policy, const node_voxels& nv,
                                            const frame_plan<M>& plan, std::uint32_t first_new,
                                            float voxel_size) {
  buffer<std::uint64_t, M> added;
  buffer<std::uint32_t, M> added_surv;
  added_voxels(policy, nv, plan, first_new, added, added_surv);
  component_voxels<M> out;
  out.survivors = survivors_of(policy, plan);
  const std::size_t r = out.survivors.size();
  const component_parts cp{out.survivors.view(), added_surv.view(), nv.records, first_new};
  out.start = buffer<std::uint32_t, M>(policy, r + 1);
  const std::size_t u = range_offsets(
      policy, r,
      [=] DISC_HD(std::size_t p) { return cp.base_size(p) + cp.added_end(p) - cp.added_begin(p); },
      out.start.view());
  out.keys = buffer<std::uint64_t, M>(policy, u);
  auto ov = out.keys.view();
  auto st = out.start.view();
  const view<const std::uint64_t> av = added.view();
  buffer<std::uint32_t, M> base_offsets(policy, r + 1);
  const std::size_t bases = range_offsets(
      policy, r, [=] DISC_HD(std::size_t p) { return cp.base_size(p); }, base_offsets.view());
  const auto heap = nv.heap;
  for_each_range_element(policy, base_offsets.view(), bases,
                         [=] DISC_HD(std::uint32_t p, std::uint32_t i, std::size_t) {
                           const std::uint64_t key =
                               heap[cp.rec[cp.survivors[p]].voxel_begin + i].bits;
                           const std::uint32_t b = cp.added_begin(p), e = cp.added_end(p);
                           ov[st[p] + i + lower_index(av.subview(b, e - b), key)] = key;
                         });
  for_each_index(policy, added.size(), [=] DISC_HD(std::size_t j) {
    const std::uint32_t p = lower_index(cp.survivors, cp.added_survivor[j]);
    const std::uint32_t b = cp.added_begin(p);
    std::uint32_t in_base = 0;
    if (cp.base_size(p) > 0) {
      const instance_record& x = cp.rec[cp.survivors[p]];
      in_base = lower_index(heap.subview(x.voxel_begin, x.voxel_count), voxel_key{av[j]});
    }
    ov[st[p] + (static_cast<std::uint32_t>(j) - b) + in_base] = av[j];
  });
  out.boxes = component_boxes(policy, cp, added, added_surv, voxel_size);
  return out;
}

}  // namespace disc::detail

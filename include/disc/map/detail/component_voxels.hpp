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

/// Hit counts add up to 65535 and stay there (associative, as a reduction needs).
struct saturating_hits {
  DISC_HD std::uint16_t operator()(std::uint32_t a, std::uint32_t b) const {
    return static_cast<std::uint16_t>(a + b < 65535u ? a + b : 65535u);
  }
};

/// The cube of a voxel.
DISC_HD inline aabb<float> voxel_cube(voxel_key k, float voxel_size) {
  const vec3f lo = k.corner(voxel_size);
  return {lo, lo + vec3f{voxel_size, voxel_size, voxel_size}};
}

/// The changed components' voxels, grouped by survivor, ascending within each.
template <memory_space M>
struct component_voxels {
  buffer<std::uint64_t, M> keys;       ///< voxel key bits
  buffer<std::uint16_t, M> hits;       ///< per voxel: the observations that contained it
  buffer<std::uint32_t, M> survivors;  ///< unique, ascending
  buffer<aabb<float>, M> boxes;        ///< per survivor
  buffer<std::uint32_t, M> start;      ///< per survivor + 1: first voxel in keys
};

/// (survivor, voxel) pairs with their hit counts.
template <memory_space M>
struct survivor_voxels {
  buffer<std::uint64_t, M> keys;
  buffer<std::uint32_t, M> surv;
  buffer<std::uint16_t, M> hits;
};

/// Every voxel of the changed nodes that are not their survivor's base, with its survivor and
/// hits, in node order (repeats included).
template <class P, class M = memory_space_t<P>>
survivor_voxels<M> member_voxels(const P& policy, const node_voxels& nv,
                                 const frame_plan<M>& plan) {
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
  survivor_voxels<M> out{buffer<std::uint64_t, M>(policy, total),
                         buffer<std::uint32_t, M>(policy, total),
                         buffer<std::uint16_t, M>(policy, total)};
  auto kv = out.keys.view();
  auto uv = out.surv.view();
  auto hv = out.hits.view();
  for_each_range_element(policy, offsets.view(), total,
                         [=] DISC_HD(std::uint32_t j, std::uint32_t i, std::size_t t) {
                           kv[t] = nv.at(cn[j], i).bits;
                           uv[t] = sv[j];
                           hv[t] = nv.hits_at(cn[j], i);
                         });
  return out;
}

/// The unique (survivor, voxel) pairs of `v`, grouped by survivor and ascending, hits summed. The
/// two stable radix sorts (the minor key first) order a permutation, so the hits ride along
/// without a sort of their own, and repeats fold in one reduction over it.
template <class P, class M = memory_space_t<P>>
survivor_voxels<M> unique_pairs(const P& policy, const survivor_voxels<M>& v) {
  const std::size_t n = v.keys.size();
  buffer<std::uint64_t, M> keys(policy, n);
  copy(policy, v.keys, keys);
  buffer<std::uint32_t, M> order(policy, n), surv(policy, n), first(policy, n);
  sequence(policy, order, 0u);
  sort_by_key(policy, keys, order);
  gather(policy, order, v.surv, surv);
  sort_by_key(policy, surv, order);
  buffer<std::uint16_t, M> hits(policy, n);
  gather(policy, order, v.hits, hits);
  survivor_voxels<M> out{buffer<std::uint64_t, M>(policy, 0), buffer<std::uint32_t, M>(policy, 0),
                         buffer<std::uint16_t, M>(policy, n)};
  auto kv = v.keys.view();
  auto uv = v.surv.view();
  const std::size_t u = reduce_by_key(
      policy, order, hits, first, out.hits, saturating_hits{},
      [=] DISC_HD(std::uint32_t a, std::uint32_t b) { return uv[a] == uv[b] && kv[a] == kv[b]; });
  out.keys = buffer<std::uint64_t, M>(policy, u);
  out.surv = buffer<std::uint32_t, M>(policy, u);
  gather(policy, first.view().first(u), v.keys, out.keys);
  gather(policy, first.view().first(u), v.surv, out.surv);
  out.hits.resize(policy, u);
  return out;
}

/// What the changed nodes bring to their survivors' bases: the unique pairs, where each meets its
/// survivor's base, and those new to it (the others repeat a base voxel and add to its hits).
template <memory_space M>
struct brought_voxels {
  survivor_voxels<M> pairs;              ///< unique, grouped by survivor, ascending
  buffer<std::uint32_t, M> base_rank;    ///< per pair: the base voxels below it
  buffer<std::uint32_t, M> added;        ///< the pairs new to their base, ascending
  buffer<std::uint64_t, M> added_keys;   ///< per added pair
  buffer<std::uint32_t, M> added_surv;   ///< per added pair
  buffer<std::uint32_t, M> added_start;  ///< per survivor + 1: its first entry in added
};

/// `first_new`: the first id a new instance gets (ids below it have a base record); `survivors`:
/// the plan's, unique and ascending.
template <class P, class M = memory_space_t<P>>
brought_voxels<M> bring_voxels(const P& policy, const node_voxels& nv, const frame_plan<M>& plan,
                               std::uint32_t first_new, view<const std::uint32_t> survivors) {
  brought_voxels<M> b;
  b.pairs = unique_pairs(policy, member_voxels(policy, nv, plan));
  const std::size_t n = b.pairs.keys.size(), r = survivors.size();
  b.base_rank = buffer<std::uint32_t, M>(policy, n);
  const auto rec = nv.records;
  const auto heap = nv.heap;
  auto kv = b.pairs.keys.view();
  auto uv = b.pairs.surv.view();
  auto rank = b.base_rank.view();
  for_each_index(policy, n, [=] DISC_HD(std::size_t j) {
    if (uv[j] >= first_new) {
      rank[j] = 0;
      return;
    }
    const instance_record& x = rec[uv[j]];
    rank[j] = lower_index(heap.subview(x.voxel_begin, x.voxel_count), voxel_key{kv[j]});
  });
  b.added = buffer<std::uint32_t, M>(policy, n);
  const std::size_t a = select_indices(policy, n, b.added, [=] DISC_HD(std::uint32_t j) {
    if (uv[j] >= first_new) return true;
    const instance_record& x = rec[uv[j]];
    return rank[j] == x.voxel_count || heap[x.voxel_begin + rank[j]].bits != kv[j];
  });
  b.added.resize(policy, a);
  b.added_keys = buffer<std::uint64_t, M>(policy, a);
  b.added_surv = buffer<std::uint32_t, M>(policy, a);
  gather(policy, b.added, b.pairs.keys, b.added_keys);
  gather(policy, b.added, b.pairs.surv, b.added_surv);
  b.added_start = buffer<std::uint32_t, M>(policy, r + 1);
  auto as = b.added_start.view();
  const view<const std::uint32_t> asv = b.added_surv.view();
  for_each_index(policy, r + 1, [=] DISC_HD(std::size_t p) {
    as[p] = p < r ? lower_index(asv, survivors[p]) : static_cast<std::uint32_t>(asv.size());
  });
  return b;
}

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
                                       const brought_voxels<M>& b, float voxel_size) {
  const std::size_t n = b.added_keys.size(), r = cp.survivors.size();
  buffer<aabb<float>, M> cubes(policy, n);
  auto cb = cubes.view();
  auto av = b.added_keys.view();
  for_each_index(policy, n,
                 [=] DISC_HD(std::size_t i) { cb[i] = voxel_cube(voxel_key{av[i]}, voxel_size); });
  buffer<std::uint32_t, M> groups(policy, n);
  buffer<aabb<float>, M> grown(policy, n);
  const std::size_t g = reduce_by_key(policy, b.added_surv, cubes, groups, grown, box_union{});
  buffer<aabb<float>, M> boxes(policy, r);
  auto bv = boxes.view();
  const view<const std::uint32_t> gv = groups.view().first(g);
  auto wv = grown.view();
  for_each_index(policy, r, [=] DISC_HD(std::size_t p) {
    aabb<float> box = cp.base_size(p) > 0 ? cp.rec[cp.survivors[p]].box : aabb<float>::empty();
    const std::uint32_t at = lower_index(gv, cp.survivors[p]);
    if (at < gv.size() && gv[at] == cp.survivors[p]) box = merge(box, wv[at]);
    bv[p] = box;
  });
  return boxes;
}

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
  const std::size_t bases = range_offsets(
      policy, r, [=] DISC_HD(std::size_t p) { return cp.base_size(p); }, base_offsets.view());
  const auto hits = nv.hits;
  for_each_range_element(policy, base_offsets.view(), bases,
                         [=] DISC_HD(std::uint32_t p, std::uint32_t i, std::size_t) {
                           const std::uint32_t k = cp.base_begin(p) + i;
                           const auto added =
                               cp.added_keys.subview(cp.added_start[p], cp.added_count(p));
                           const std::size_t at = st[p] + i + lower_index(added, cp.heap[k].bits);
                           ov[at] = cp.heap[k].bits;
                           oh[at] = hits[k];
                         });
  auto kv = b.pairs.keys.view();
  auto uv = b.pairs.surv.view();
  auto hv = b.pairs.hits.view();
  auto rank = b.base_rank.view();
  const view<const std::uint32_t> added = b.added.view();
  for_each_index(policy, kv.size(), [=] DISC_HD(std::size_t j) {
    const std::uint32_t p = lower_index(cp.survivors, uv[j]);
    const std::uint32_t q = lower_index(added, static_cast<std::uint32_t>(j));
    const std::size_t at = st[p] + rank[j] + (q - cp.added_start[p]);
    if (q < added.size() && added[q] == j) {
      ov[at] = kv[j];
      oh[at] = hv[j];
    } else {
      oh[at] = saturating_hits{}(oh[at], hv[j]);
    }
  });
}

template <class P, class M = memory_space_t<P>>
component_voxels<M> gather_component_voxels(const P& policy, const node_voxels& nv,
                                            const frame_plan<M>& plan, std::uint32_t first_new,
                                            float voxel_size) {
  component_voxels<M> out;
  out.survivors = survivors_of(policy, plan);
  const auto b = bring_voxels(policy, nv, plan, first_new, out.survivors.view());
  const std::size_t r = out.survivors.size();
  const component_parts cp{out.survivors.view(),
                           b.added_start.view(),
                           b.added_keys.view(),
                           nv.records,
                           nv.heap,
                           first_new};
  out.start = buffer<std::uint32_t, M>(policy, r + 1);
  const std::size_t u = range_offsets(
      policy, r, [=] DISC_HD(std::size_t p) { return cp.base_size(p) + cp.added_count(p); },
      out.start.view());
  out.keys = buffer<std::uint64_t, M>(policy, u);
  out.hits = buffer<std::uint16_t, M>(policy, u);
  place_voxels(policy, nv, cp, b, out);
  out.boxes = component_boxes(policy, cp, b, voxel_size);
  return out;
}

}  // namespace disc::detail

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
#include <disc/core/detail/runs.hpp>
#include <disc/core/detail/segmented_reduce.hpp>
#include <disc/core/detail/sorted_search.hpp>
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

/// The changed components' voxels, grouped by survivor (frame_plan::survivors), ascending within
/// each.
template <memory_space M>
struct component_voxels {
  buffer<std::uint64_t, M> keys;   ///< voxel key bits
  buffer<std::uint16_t, M> hits;   ///< per voxel: the observations that contained it
  buffer<aabb<float>, M> boxes;    ///< per survivor
  buffer<std::uint32_t, M> start;  ///< per survivor + 1: first voxel in keys
};

/// (survivor, voxel) pairs with their hit counts.
template <memory_space M>
struct survivor_voxels {
  buffer<std::uint64_t, M> keys;
  buffer<std::uint32_t, M> surv;
  buffer<std::uint16_t, M> hits;
};

/// The voxels changed node nodes[j] brings to its survivor: none when it is the survivor's base.
struct brought_voxel_count {
  node_voxels nv;
  view<const std::uint32_t> nodes;
  view<const std::uint32_t> survivor;
  DISC_HD std::uint32_t operator()(std::size_t j) const {
    const bool base = nv.is_instance(nodes[j]) && nv.active[nodes[j]] == survivor[j];
    return base ? 0u : nv.size(nodes[j]);
  }
};

/// Pair t: voxel i of changed node nodes[j], with its survivor and hits.
struct member_voxel {
  node_voxels nv;
  view<const std::uint32_t> nodes;
  view<const std::uint32_t> survivor;
  view<std::uint64_t> keys;
  view<std::uint32_t> surv;
  view<std::uint16_t> hits;
  DISC_HD void operator()(std::uint32_t j, std::uint32_t i, std::size_t t) const {
    keys[t] = nv.at(nodes[j], i).bits;
    surv[t] = survivor[j];
    hits[t] = nv.hits_at(nodes[j], i);
  }
};

/// Every voxel of the changed nodes that are not their survivor's base, with its survivor and
/// hits, in node order (repeats included).
template <class P, class M = memory_space_t<P>>
survivor_voxels<M> member_voxels(const P& policy, const node_voxels& nv,
                                 const frame_plan<M>& plan) {
  auto cn = plan.nodes.view();
  auto sv = plan.survivor.view();
  buffer<std::uint32_t, M> offsets(policy, plan.nodes.size() + 1);
  const std::size_t total = plan.brought_voxels;
  range_offsets_known(policy, plan.nodes.size(), brought_voxel_count{nv, cn, sv}, offsets.view());
  survivor_voxels<M> out{buffer<std::uint64_t, M>(policy, total),
                         buffer<std::uint32_t, M>(policy, total),
                         buffer<std::uint16_t, M>(policy, total)};
  for_each_range_element(
      policy, offsets.view(), total,
      member_voxel{nv, cn, sv, out.keys.view(), out.surv.view(), out.hits.view()});
  return out;
}

/// Whether position j of the sorted permutation starts a new (survivor, voxel).
struct is_new_survivor_voxel {
  view<const std::uint32_t> order;
  view<const std::uint32_t> surv;
  view<const std::uint64_t> keys;
  DISC_HD bool operator()(std::uint32_t j) const {
    if (j == 0) return true;
    const std::uint32_t a = order[j - 1], b = order[j];
    return surv[a] != surv[b] || keys[a] != keys[b];
  }
};

/// Writes unique pair r: its (voxel, survivor) and the saturating sum of its repeats' hits,
/// positions [start[r], start[r + 1]) of the sorted permutation. A thread per pair: a voxel
/// repeats in a few members at most.
struct write_unique_pair {
  view<const std::uint32_t> order, start;
  view<const std::uint64_t> keys;
  view<const std::uint32_t> surv;
  view<const std::uint16_t> hits;
  view<std::uint64_t> out_keys;
  view<std::uint32_t> out_surv;
  view<std::uint16_t> out_hits;
  DISC_HD void operator()(std::size_t r) const {
    const std::uint32_t first = order[start[r]];
    std::uint32_t sum = 0;
    for (std::uint32_t j = start[r]; j < start[r + 1]; ++j)
      sum = saturating_hits{}(sum, hits[order[j]]);
    out_keys[r] = keys[first];
    out_surv[r] = surv[first];
    out_hits[r] = static_cast<std::uint16_t>(sum);
  }
};

/// The unique (survivor, voxel) pairs of `v`, grouped by survivor and ascending, hits summed. The
/// two stable radix sorts (the minor key first) order a permutation, so the hits ride along
/// without a sort of their own, and repeats fold over the permutation's runs.
template <class P, class M = memory_space_t<P>>
survivor_voxels<M> unique_pairs(const P& policy, const survivor_voxels<M>& v, int id_bits) {
  const std::size_t n = v.keys.size();
  buffer<std::uint64_t, M> keys(policy, n);
  buffer<std::uint32_t, M> order(policy, n), surv(policy, n), start(policy, n + 1);
  for_each_indices(policy, copy_loop(v.keys, keys), sequence_loop(order, 0u));
  sort_by_key(policy, keys, order);
  gather(policy, order, v.surv, surv);
  sort_by_key_bits(policy, surv.view(), order.view(), id_bits);
  const std::size_t u = run_offsets(
      policy, n, is_new_survivor_voxel{order.view(), v.surv.view(), v.keys.view()}, start.view());
  survivor_voxels<M> out{buffer<std::uint64_t, M>(policy, u), buffer<std::uint32_t, M>(policy, u),
                         buffer<std::uint16_t, M>(policy, u)};
  for_each_index(
      policy, u,
      write_unique_pair{order.view(), start.view(), v.keys.view(), v.surv.view(), v.hits.view(),
                        out.keys.view(), out.surv.view(), out.hits.view()});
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

/// A brought pair j (survivor surv[j], voxel keys[j]) against its survivor's base: the base voxels
/// below it (rank), and whether it is new to the base (a new id has no base).
struct base_rank_of {
  view<const instance_record> rec;
  view<const voxel_key> heap;
  view<std::uint64_t> keys;
  view<std::uint32_t> surv;
  view<std::uint32_t> rank;
  std::uint32_t first_new;
  DISC_HD void operator()(std::size_t j) const {
    if (surv[j] >= first_new) {
      rank[j] = 0;
      return;
    }
    const instance_record& x = rec[surv[j]];
    rank[j] = lower_index(heap.subview(x.voxel_begin, x.voxel_count), voxel_key{keys[j]});
  }
};

/// Whether brought pair j (ranked by base_rank_of) is new to its survivor's base.
struct is_added_pair {
  view<const instance_record> rec;
  view<const voxel_key> heap;
  view<std::uint64_t> keys;
  view<std::uint32_t> surv;
  view<std::uint32_t> rank;
  std::uint32_t first_new;
  DISC_HD bool operator()(std::uint32_t j) const {
    if (surv[j] >= first_new) return true;
    const instance_record& x = rec[surv[j]];
    return rank[j] == x.voxel_count || heap[x.voxel_begin + rank[j]].bits != keys[j];
  }
};

/// starts[p] = the first added pair of survivor p (r survivors; starts[r] = the added pairs).
struct added_start_of {
  view<std::uint32_t> starts;
  view<const std::uint32_t> added_surv;
  view<const std::uint32_t> survivors;
  std::size_t r;
  DISC_HD void operator()(std::size_t p) const {
    starts[p] = p < r ? lower_index(added_surv, survivors[p])
                      : static_cast<std::uint32_t>(added_surv.size());
  }
};

/// `first_new`: the first id a new instance gets (ids below it have a base record); `survivors`:
/// the plan's, unique and ascending.
template <class P, class M = memory_space_t<P>>
brought_voxels<M> bring_voxels(const P& policy, const node_voxels& nv, const frame_plan<M>& plan,
                               std::uint32_t first_new, view<const std::uint32_t> survivors) {
  brought_voxels<M> b;
  b.pairs = unique_pairs(policy, member_voxels(policy, nv, plan), plan.id_bits());
  const std::size_t n = b.pairs.keys.size(), r = survivors.size();
  b.base_rank = buffer<std::uint32_t, M>(policy, n);
  const auto rec = nv.records;
  const auto heap = nv.heap;
  auto kv = b.pairs.keys.view();
  auto uv = b.pairs.surv.view();
  auto rank = b.base_rank.view();
  for_each_index(policy, n, base_rank_of{rec, heap, kv, uv, rank, first_new});
  b.added = buffer<std::uint32_t, M>(policy, n);
  const std::size_t a =
      select_indices(policy, n, b.added, is_added_pair{rec, heap, kv, uv, rank, first_new});
  b.added.resize(policy, a);
  b.added_keys = buffer<std::uint64_t, M>(policy, a);
  b.added_surv = buffer<std::uint32_t, M>(policy, a);
  for_each_indices(policy, gather_loop(b.added, b.pairs.keys, b.added_keys),
                   gather_loop(b.added, b.pairs.surv, b.added_surv));
  b.added_start = buffer<std::uint32_t, M>(policy, r + 1);
  for_each_index(policy, r + 1,
                 added_start_of{b.added_start.view(), b.added_surv.view(), survivors, r});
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
  const auto b = bring_voxels(policy, nv, plan, first_new, plan.survivors.view());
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

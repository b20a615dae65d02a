// What a frame's changed nodes bring to their survivors: every voxel of the members that are not
// a survivor's base, folded into unique (survivor, voxel) pairs with their hits summed, each
// placed against its survivor's base (the base voxels below it, and whether it is new there).
// Two stable radix sorts order a permutation of the members' voxels; one scan over it counts the
// unique pairs and those new to their base, so one read sizes everything.
#pragma once

#include <disc/core.hpp>
#include <disc/core/detail/csr.hpp>
#include <disc/core/detail/sort_bits.hpp>
#include <disc/core/detail/sorted_search.hpp>
#include <disc/map/detail/plan.hpp>
#include <disc/map/detail/region.hpp>
#include <disc/map/instance_map.hpp>

#include <cstdint>
#include <tuple>

namespace disc::detail {

/// Hit counts add up to 65535 and stay there (associative, as a reduction needs).
struct saturating_hits {
  DISC_HD std::uint16_t operator()(std::uint32_t a, std::uint32_t b) const {
    return static_cast<std::uint16_t>(a + b < 65535u ? a + b : 65535u);
  }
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

/// The members' voxels in their sorted permutation (by survivor, then voxel), against the
/// survivors' bases (ids below first_new have one).
struct sorted_members {
  view<const std::uint32_t> order;
  view<const std::uint64_t> keys;
  view<const std::uint32_t> surv;
  view<const std::uint16_t> hits;
  view<const instance_record> rec;
  view<const voxel_key> heap;
  std::uint32_t first_new = 0;

  [[nodiscard]] DISC_HD std::size_t size() const { return order.size(); }
  /// Whether position j starts a (survivor, voxel) pair.
  [[nodiscard]] DISC_HD bool starts_pair(std::size_t j) const {
    if (j == 0) return true;
    const std::uint32_t a = order[j - 1], b = order[j];
    return surv[a] != surv[b] || keys[a] != keys[b];
  }
  /// The base voxels below position j's voxel; `added` when its survivor's base lacks it.
  DISC_HD std::uint32_t base_rank(std::size_t j, bool& added) const {
    const std::uint32_t i = order[j];
    added = true;
    if (surv[i] >= first_new) return 0;
    const instance_record& x = rec[surv[i]];
    const std::uint32_t r =
        lower_index(heap.subview(x.voxel_begin, x.voxel_count), voxel_key{keys[i]});
    added = r == x.voxel_count || heap[x.voxel_begin + r].bits != keys[i];
    return r;
  }
};

/// How many unique pairs, and pairs new to their base, precede a position.
struct pair_counts {
  std::uint32_t pairs = 0, added = 0;
};
struct add_pair_counts {
  DISC_HD pair_counts operator()(pair_counts a, pair_counts b) const {
    return {a.pairs + b.pairs, a.added + b.added};
  }
};

/// at[j] = whether position j starts a pair, and one new to its base (whose rank goes to
/// rank_at[j]); at[n] = none: scanned exclusively, the slots of pair j and the totals.
struct mark_pair {
  sorted_members m;
  view<pair_counts> at;
  view<std::uint32_t> rank_at;
  DISC_HD void operator()(std::size_t j) const {
    if (j == m.size() || !m.starts_pair(j)) {
      at[j] = {};
      return;
    }
    bool added = false;
    rank_at[j] = m.base_rank(j, added);
    at[j] = {1u, added ? 1u : 0u};
  }
};

/// Writes the pair starting at position j to its slot: voxel, survivor, the saturating sum of
/// its repeats' hits (a voxel repeats in a few members at most), base rank, and, when it is new
/// to its base, its entry in the added list.
struct write_pair {
  sorted_members m;
  view<const pair_counts> at;
  view<const std::uint32_t> rank_at;
  view<std::uint64_t> keys;
  view<std::uint32_t> surv;
  view<std::uint16_t> hits;
  view<std::uint32_t> base_rank;
  view<std::uint32_t> added;
  view<std::uint64_t> added_keys;
  view<std::uint32_t> added_surv;
  DISC_HD void operator()(std::size_t j) const {
    const pair_counts a = at[j], b = at[j + 1];
    if (b.pairs == a.pairs) return;
    const std::uint32_t i = m.order[j], r = a.pairs;
    std::uint32_t sum = m.hits[i];
    for (std::size_t e = j + 1; e < m.size() && !m.starts_pair(e); ++e)
      sum = saturating_hits{}(sum, m.hits[m.order[e]]);
    keys[r] = m.keys[i];
    surv[r] = m.surv[i];
    hits[r] = static_cast<std::uint16_t>(sum);
    base_rank[r] = rank_at[j];
    if (b.added == a.added) return;
    added[a.added] = r;
    added_keys[a.added] = m.keys[i];
    added_surv[a.added] = m.surv[i];
  }
};

/// One radix key for a (survivor, voxel) pair: the survivor id above the voxel's region code
/// (row-major x, y, z in the voxel range of a box that holds every brought voxel, which keeps
/// the voxel keys' order). Sorting it orders the pairs by survivor, then voxel, in id bits +
/// code bits (about 32 for a frame of a large scene) where a voxel key alone takes 64. Not
/// `fits` when the box is unknown or its range has no 32-bit code.
struct pair_sort_code {
  region_coder coder;
  int bits = 64;
  bool fits = false;

  /// The code for voxels whose cubes make up `box` (voxel_range's reading) and ids below
  /// 2^id_bits.
  static pair_sort_code of(const aabb<float>& box, float voxel_size, int id_bits) {
    pair_sort_code c;
    if (!is_valid(box) || !(voxel_size > 0)) return c;
    const voxel_range r = voxel_range::of(box, voxel_size);
    c.coder = region_coder::of({r.lo[0], r.lo[1], r.lo[2]}, {r.hi[0], r.hi[1], r.hi[2]});
    c.bits = id_bits + c.coder.bits;
    c.fits = c.coder.framed && c.bits <= 64;
    return c;
  }
  [[nodiscard]] DISC_HD std::uint64_t key(std::uint32_t survivor, voxel_key k) const {
    return (std::uint64_t{survivor} << coder.bits) | coder.name(k);
  }
};

/// sort_keys[i] = pair i's sort code, order[i] = i.
struct write_pair_sort_key {
  pair_sort_code code;
  view<const std::uint64_t> keys;
  view<const std::uint32_t> surv;
  view<std::uint64_t> sort_keys;
  view<std::uint32_t> order;
  DISC_HD void operator()(std::size_t i) const {
    sort_keys[i] = code.key(surv[i], voxel_key{keys[i]});
    order[i] = static_cast<std::uint32_t>(i);
  }
};

/// The permutation that orders v by (survivor, voxel), stably: one sort of `code`'s keys where
/// it fits, else by voxel, then by survivor.
template <class P, class M = memory_space_t<P>>
buffer<std::uint32_t, M> pair_order(const P& policy, const survivor_voxels<M>& v, int id_bits,
                                    const pair_sort_code& code) {
  const std::size_t n = v.keys.size();
  buffer<std::uint64_t, M> keys(policy, n);
  buffer<std::uint32_t, M> order(policy, n);
  if (code.fits) {
    for_each_index(policy, n, write_pair_sort_key{code, v.keys, v.surv, keys.view(), order.view()});
    sort_by_key_bits(policy, keys, order, code.bits);
    return order;
  }
  buffer<std::uint32_t, M> surv(policy, n);
  for_each_indices(policy, copy_loop(v.keys, keys), sequence_loop(order, 0u));
  sort_by_key(policy, keys, order);
  gather(policy, order, v.surv, surv);
  sort_by_key_bits(policy, surv, order, id_bits);
  return order;
}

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
/// the plan's, unique and ascending. One wait for the device: the pairs' counts.
template <class P, class M = memory_space_t<P>>
brought_voxels<M> bring_voxels(const P& policy, const node_voxels& nv, const frame_plan<M>& plan,
                               std::uint32_t first_new, view<const std::uint32_t> survivors,
                               float voxel_size) {
  const survivor_voxels<M> members = member_voxels(policy, nv, plan);
  const buffer<std::uint32_t, M> order =
      pair_order(policy, members, plan.id_bits(),
                 pair_sort_code::of(plan.brought_box, voxel_size, plan.id_bits()));
  const std::size_t n = order.size(), r = survivors.size();
  const sorted_members m{order.view(),
                         members.keys.view(),
                         members.surv.view(),
                         members.hits.view(),
                         nv.records,
                         nv.heap,
                         first_new};
  buffer<pair_counts, M> at(policy, n + 1);
  buffer<std::uint32_t, M> rank_at(policy, n);
  for_each_index(policy, n + 1, mark_pair{m, at.view(), rank_at.view()});
  exclusive_scan(policy, at, at, pair_counts{}, add_pair_counts{});
  const auto [c] = read_each(policy, at.view().subview(n, 1));
  brought_voxels<M> b;
  b.pairs = {buffer<std::uint64_t, M>(policy, c.pairs), buffer<std::uint32_t, M>(policy, c.pairs),
             buffer<std::uint16_t, M>(policy, c.pairs)};
  b.base_rank = buffer<std::uint32_t, M>(policy, c.pairs);
  b.added = buffer<std::uint32_t, M>(policy, c.added);
  b.added_keys = buffer<std::uint64_t, M>(policy, c.added);
  b.added_surv = buffer<std::uint32_t, M>(policy, c.added);
  for_each_index(policy, n,
                 write_pair{m, at.view(), rank_at.view(), b.pairs.keys.view(), b.pairs.surv.view(),
                            b.pairs.hits.view(), b.base_rank.view(), b.added.view(),
                            b.added_keys.view(), b.added_surv.view()});
  b.added_start = buffer<std::uint32_t, M>(policy, r + 1);
  for_each_index(policy, r + 1,
                 added_start_of{b.added_start.view(), b.added_surv.view(), survivors, r});
  return b;
}

}  // namespace disc::detail

// The relation layer of the scene graph: which alive instances share voxels or touch (a voxel of
// one within the 26-neighbourhood of a voxel of the other), with counts, from one sort of
// voxels and their dilations. `adjacency` counts the whole map (O(28 x map voxels));
// relations.hpp recounts only the edges of changed instances, which is what disc::mapper keeps.
#pragma once

#include <disc/core.hpp>
#include <disc/core/detail/csr.hpp>
#include <disc/core/detail/sorted_search.hpp>
#include <disc/core/functional.hpp>
#include <disc/map/instance_map.hpp>

#include <cstdint>

namespace disc {

/// Edges (first < second) between alive instances, ascending by (first, second).
template <memory_space M>
struct instance_adjacency {
  buffer<std::uint32_t, M> first, second;
  buffer<std::uint32_t, M> shared;    ///< voxels both own
  buffer<std::uint32_t, M> contacts;  ///< (voxel of first, voxel of second) pairs at most one
                                      ///< voxel apart per axis (shared voxels included)
  std::size_t size = 0;
};

namespace detail {

/// Entry tag: bit 31 set for a dilated copy (a neighbour key of the owner's voxel).
inline constexpr std::uint32_t dilated_tag = 0x80000000u;

/// The instances whose edges a count covers: every instance, or the sorted `ids`.
struct edge_scope {
  view<const std::uint32_t> ids;
  bool all = true;
  DISC_HD bool contains(std::uint32_t id) const {
    return all || sorted_find(ids, id) != ids.size();
  }
};

/// Entries of instance ids[i]: 28 per voxel (the voxel and its 27 dilated copies).
struct dilated_range_size {
  view<const instance_record> rec;
  view<const std::uint32_t> ids;
  DISC_HD std::uint32_t operator()(std::size_t i) const { return rec[ids[i]].voxel_count * 28u; }
};

/// Entry t, number k of instance ids[i]: for voxel k / 28, the voxel itself (k % 28 == 27) or its
/// dilated copy at offset k % 28 (~0 outside the key range).
struct dilated_entry {
  view<const instance_record> rec;
  view<const voxel_key> heap;
  view<const std::uint32_t> ids;
  view<std::uint64_t> keys;
  view<std::uint32_t> tags;
  DISC_HD void operator()(std::uint32_t i, std::uint32_t k, std::size_t t) const {
    const voxel_key v = heap[rec[ids[i]].voxel_begin + k / 28];
    const std::uint32_t d = k % 28;
    if (d == 27) {
      keys[t] = v.bits;
      tags[t] = ids[i];
      return;
    }
    voxel_key w;
    const bool ok = v.offset(int(d / 9) - 1, int(d / 3 % 3) - 1, int(d % 3) - 1, w);
    keys[t] = ok ? w.bits : ~std::uint64_t(0);
    tags[t] = ids[i] | dilated_tag;
  }
};

/// The voxels of `ids` as (key, id), each followed by its 27 dilated copies (key + offset,
/// id | dilated_tag), written from `at` on; a neighbour outside the key range gets the key ~0,
/// which sorts last and pairs with nothing.
template <class P, class M>
void dilated_entries(const P& policy, view<const instance_record> rec, view<const voxel_key> heap,
                     view<const std::uint32_t> ids, buffer<std::uint64_t, M>& keys,
                     buffer<std::uint32_t, M>& tags, std::size_t at) {
  buffer<std::uint32_t, M> offsets(policy, ids.size() + 1);
  const std::size_t total =
      range_offsets(policy, ids.size(), dilated_range_size{rec, ids}, offsets.view());
  for_each_range_element(policy, offsets.view(), total,
                         dilated_entry{rec, heap, ids, keys.view().subview(at, total),
                                       tags.view().subview(at, total)});
}

/// Whether sorted entry j stays: the first of its key and tag, or a dilated one (all stay).
struct is_kept_entry {
  view<std::uint64_t> keys;
  view<std::uint32_t> tags;
  DISC_HD bool operator()(std::uint32_t j) const {
    return j == 0 || keys[j] != keys[j - 1] || tags[j] != tags[j - 1]
           || (tags[j] & dilated_tag) != 0;
  }
};

/// Sorts entries by key, plain before dilated within a key, and drops repeated plain entries
/// (an owner's voxel listed twice); dilated ones all stay, each is one (voxel, neighbour) pair.
template <class P, class M>
void sort_entries(const P& policy, buffer<std::uint64_t, M>& keys, buffer<std::uint32_t, M>& tags) {
  sort_by_key(policy, tags, keys);  // plain tags (< 2^31) first, stably
  sort_by_key(policy, keys, tags);  // then by key, keeping plain before dilated
  buffer<std::uint32_t, M> keep(policy, keys.size());
  const std::size_t n =
      select_indices(policy, keys.size(), keep, is_kept_entry{keys.view(), tags.view()});
  if (n == keys.size()) return;
  buffer<std::uint64_t, M> k2(policy, n);
  buffer<std::uint32_t, M> t2(policy, n);
  gather(policy, keep.view().first(n), keys, k2);
  gather(policy, keep.view().first(n), tags, t2);
  keys = std::move(k2);
  tags = std::move(t2);
}

/// The plain entries at the start of run r.
DISC_HD inline std::uint32_t plain_in_run(view<const std::uint32_t> rs,
                                          view<const std::uint32_t> tv, std::size_t r) {
  std::uint32_t p = 0;
  while (rs[r] + p < rs[r + 1] && (tv[rs[r] + p] & dilated_tag) == 0)
    ++p;
  return p;
}

/// The pairs of run r (at rs[r]) with p plain and d dilated entries: p(p-1)/2 shared pairs and
/// p*d contact pairs, none for the run of out-of-range keys (~0).
struct run_pair_count {
  view<const std::uint32_t> rs;
  view<const std::uint32_t> tv;
  view<const std::uint64_t> kv;
  DISC_HD std::uint32_t operator()(std::size_t r) const {
    const std::uint32_t p = plain_in_run(rs, tv, r), d = rs[r + 1] - rs[r] - p;
    return kv[rs[r]] == ~std::uint64_t(0) ? 0u : p * (p - 1) / 2 + p * d;
  }
};

/// Pair k of run r (see run_pair_count) as cv[t] = lo << 32 | hi with its weight wv[t]
/// (shared voxels << 32 | contacts seen, see count_edges).
struct run_pair_of {
  view<const std::uint32_t> rs;
  view<const std::uint32_t> tv;
  edge_scope scope;
  view<std::uint64_t> cv;
  view<std::uint64_t> wv;
  DISC_HD void operator()(std::uint32_t r, std::uint32_t k, std::size_t t) const {
    const std::uint32_t p = plain_in_run(rs, tv, r);
    std::uint32_t a, b;
    std::uint64_t w;
    const std::uint32_t shared_pairs = p * (p - 1) / 2;
    if (k < shared_pairs) {  // k-th pair (i, j), i < j, of the plain owners
      std::uint32_t i = 0, row = p - 1;
      while (k >= row) {
        k -= row;
        ++i;
        --row;
      }
      a = tv[rs[r] + i];
      b = tv[rs[r] + i + 1 + k];
      w = scope.contains(a) || scope.contains(b) ? std::uint64_t{1} << 32 : 0u;
    } else {
      k -= shared_pairs;
      a = tv[rs[r] + k % p];
      b = tv[rs[r] + p + k / p] & ~dilated_tag;
      w = a == b ? 0u : (scope.contains(a) ? 1u : 2u);
    }
    const std::uint32_t lo = a < b ? a : b, hi = a < b ? b : a;
    cv[t] = (std::uint64_t{lo} << 32) | hi;
    wv[t] = w;
  }
};

/// Whether summed pair i is an edge: not a self pair, with a nonzero weight.
struct is_counted_pair {
  view<std::uint64_t> codes;
  view<std::uint64_t> sums;
  DISC_HD bool operator()(std::uint32_t i) const {
    return (codes[i] >> 32) != (codes[i] & 0xffffffffu) && sums[i] != 0;
  }
};

/// Edge i of the output from kept summed pair keep[i]: its ends, shared voxels and contacts
/// (seen twice per contact, halved).
struct write_edge {
  view<std::uint64_t> codes;
  view<std::uint64_t> sums;
  view<std::uint32_t> keep;
  view<std::uint32_t> first;
  view<std::uint32_t> second;
  view<std::uint32_t> shared;
  view<std::uint32_t> contacts;
  DISC_HD void operator()(std::size_t i) const {
    const std::uint64_t c = codes[keep[i]], w = sums[keep[i]];
    first[i] = static_cast<std::uint32_t>(c >> 32);
    second[i] = static_cast<std::uint32_t>(c & 0xffffffffu);
    shared[i] = static_cast<std::uint32_t>(w >> 32);
    contacts[i] = static_cast<std::uint32_t>((w & 0xffffffffu) / 2);
  }
};

/// The edges that sorted entries (sort_entries) give, counting only pairs with an endpoint in
/// `scope` whose dilated copies are among the entries. A contact between two instances of the
/// scope is seen from both sides (each one's dilation meets the other's voxel), one with an
/// instance outside it from one side only: weights 1 and 2, halved at the end.
template <class P, class M>
instance_adjacency<M> count_edges(const P& policy, const buffer<std::uint64_t, M>& keys,
                                  const buffer<std::uint32_t, M>& tags, edge_scope scope) {
  const std::size_t total = keys.size();
  auto kv = keys.view();
  auto tv = tags.view();
  buffer<std::uint32_t, M> run_start(policy, total + 1);
  const std::size_t runs = select_indices(policy, total, run_start, is_run_head<std::uint64_t>{kv});
  fill(policy, run_start.view().subview(runs, 1), static_cast<std::uint32_t>(total));
  const view<const std::uint32_t> rs = run_start.view();
  // Per run with p plain and d dilated entries: p(p-1)/2 shared pairs and p*d contact pairs.
  buffer<std::uint32_t, M> pair_offsets(policy, runs + 1);
  const std::size_t pairs =
      range_offsets(policy, runs, run_pair_count{rs, tv, kv}, pair_offsets.view());
  // Per pair: (first << 32 | second) and a weight (shared voxels << 32 | contacts seen).
  buffer<std::uint64_t, M> codes(policy, pairs);
  buffer<std::uint64_t, M> weights(policy, pairs);
  for_each_range_element(policy, pair_offsets.view(), pairs,
                         run_pair_of{rs, tv, scope, codes.view(), weights.view()});
  sort_by_key(policy, codes, weights);
  buffer<std::uint64_t, M> unique_codes(policy, pairs), sums(policy, pairs);
  const std::size_t u = reduce_by_key(policy, codes, weights, unique_codes, sums, plus{});
  // Drop self pairs (an instance meeting its own dilation) and pairs outside the scope.
  auto uc = unique_codes.view();
  auto us = sums.view();
  buffer<std::uint32_t, M> keep(policy, u);
  const std::size_t n = select_indices(policy, u, keep, is_counted_pair{uc, us});
  instance_adjacency<M> out{
      buffer<std::uint32_t, M>(policy, n), buffer<std::uint32_t, M>(policy, n),
      buffer<std::uint32_t, M>(policy, n), buffer<std::uint32_t, M>(policy, n), n};
  for_each_index(policy, n,
                 write_edge{uc, us, keep.view(), out.first.view(), out.second.view(),
                            out.shared.view(), out.contacts.view()});
  return out;
}

/// The entries of instance ids[i] and its dilations, 28 per voxel, as a count.
struct dilated_entry_count {
  view<const instance_record> rec;
  view<const std::uint32_t> ids;
  DISC_HD std::size_t operator()(std::size_t i) const {
    return rec[ids[i]].voxel_count * std::size_t{28};
  }
};

}  // namespace detail

/// The shared-voxel and contact counts of every pair of alive instances that share or touch,
/// recounted from the whole map (disc::mapper::relations keeps them current incrementally).
template <execution_policy P, class M = memory_space_t<P>>
instance_adjacency<M> adjacency(const P& policy, const instance_map<M>& map) {
  const auto ids = map.alive_ids(policy);
  auto rec = map.records();
  const std::size_t total = transform_reduce(
      policy, ids.size(), detail::dilated_entry_count{rec, ids.view()}, std::size_t{0}, plus{});
  buffer<std::uint64_t, M> keys(policy, total);
  buffer<std::uint32_t, M> tags(policy, total);
  detail::dilated_entries(policy, rec, map.heap(), ids.view(), keys, tags, 0);
  detail::sort_entries(policy, keys, tags);
  return detail::count_edges(policy, keys, tags, detail::edge_scope{});
}

}  // namespace disc

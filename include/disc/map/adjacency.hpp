// The relation layer of the scene graph: which alive instances share voxels or touch (a voxel of
// one within the 26-neighbourhood of a voxel of the other), with counts, from one sort of the
// map's voxels and their dilations. Built from a snapshot on demand, like voxel_index: O(27 x
// map voxels), never part of a frame's integration.
#pragma once

#include <disc/core.hpp>
#include <disc/core/detail/csr.hpp>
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

/// Every alive instance's voxels as (key, owner) plus 27 dilated copies (key + offset,
/// owner | dilated_tag), sorted by key with plain entries first within a key.
template <class P, class M>
std::size_t adjacency_entries(const P& policy, const instance_map<M>& map,
                              buffer<std::uint64_t, M>& keys, buffer<std::uint32_t, M>& tags) {
  const auto ids = map.alive_ids(policy);
  auto rec = map.records();
  auto heap = map.heap();
  auto iv = ids.view();
  buffer<std::uint32_t, M> offsets(policy, ids.size() + 1);
  const std::size_t total = range_offsets(
      policy, ids.size(), [=] DISC_HD(std::size_t i) { return rec[iv[i]].voxel_count * 28u; },
      offsets.view());
  keys = buffer<std::uint64_t, M>(policy, total);
  tags = buffer<std::uint32_t, M>(policy, total);
  auto kv = keys.view();
  auto tv = tags.view();
  for_each_range_element(
      policy, offsets.view(), total, [=] DISC_HD(std::uint32_t i, std::uint32_t k, std::size_t t) {
        const voxel_key v = heap[rec[iv[i]].voxel_begin + k / 28];
        const std::uint32_t d = k % 28;
        if (d == 27) {
          kv[t] = v.bits;
          tv[t] = iv[i];
          return;
        }
        const std::int64_t x = std::int64_t{v.x()} + int(d / 9) - 1,
                           y = std::int64_t{v.y()} + int(d / 3 % 3) - 1,
                           z = std::int64_t{v.z()} + int(d % 3) - 1;
        const bool ok = voxel_key::in_range(x, y, z);
        kv[t] = ok ? voxel_key::pack(static_cast<std::int32_t>(x), static_cast<std::int32_t>(y),
                                     static_cast<std::int32_t>(z))
                         .bits
                   : ~std::uint64_t(0);  // no voxel there: sorts last, alone
        tv[t] = iv[i] | dilated_tag;
      });
  sort_by_key(policy, tags, keys);  // plain tags (< 2^31) first, stably
  sort_by_key(policy, keys, tags);  // then by key, keeping plain before dilated
  return total;
}

}  // namespace detail

/// The shared-voxel and contact counts of every pair of alive instances that share or touch.
template <execution_policy P, class M = memory_space_t<P>>
instance_adjacency<M> adjacency(const P& policy, const instance_map<M>& map) {
  buffer<std::uint64_t, M> keys;
  buffer<std::uint32_t, M> tags;
  const std::size_t total = detail::adjacency_entries(policy, map, keys, tags);
  auto kv = keys.view();
  auto tv = tags.view();
  buffer<std::uint32_t, M> run_start(policy, total + 1);
  const std::size_t runs = select_indices(policy, total, run_start, [=] DISC_HD(std::uint32_t j) {
    return j == 0 || kv[j] != kv[j - 1];
  });
  run_start.resize(policy, runs + 1);
  fill(policy, run_start.view().subview(runs, 1), static_cast<std::uint32_t>(total));
  auto rs = run_start.view();
  // Per run with p plain and d dilated entries: p(p-1)/2 shared pairs and p*d contact pairs.
  buffer<std::uint32_t, M> pair_offsets(policy, runs + 1);
  const std::size_t pairs = detail::range_offsets(
      policy, runs,
      [=] DISC_HD(std::size_t r) {
        std::uint32_t p = 0;
        while (rs[r] + p < rs[r + 1] && (tv[rs[r] + p] & detail::dilated_tag) == 0)
          ++p;
        const std::uint32_t d = rs[r + 1] - rs[r] - p;
        return kv[rs[r]] == ~std::uint64_t(0) ? 0u : p * (p - 1) / 2 + p * d;
      },
      pair_offsets.view());
  // Per pair: (first << 32 | second) and a weight (shared voxels << 32 | contacts seen); a
  // contact (v, w) is seen from both sides (w in v's dilation and v in w's).
  buffer<std::uint64_t, M> codes(policy, pairs);
  buffer<std::uint64_t, M> weights(policy, pairs);  // shared << 32 | contact
  auto cv = codes.view();
  auto wv = weights.view();
  detail::for_each_range_element(
      policy, pair_offsets.view(), pairs,
      [=] DISC_HD(std::uint32_t r, std::uint32_t k, std::size_t t) {
        std::uint32_t p = 0;
        while (rs[r] + p < rs[r + 1] && (tv[rs[r] + p] & detail::dilated_tag) == 0)
          ++p;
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
          w = std::uint64_t{1} << 32;
        } else {
          k -= shared_pairs;
          a = tv[rs[r] + k % p];
          b = tv[rs[r] + p + k / p] & ~detail::dilated_tag;
          w = a == b ? 0u : 1u;
        }
        const std::uint32_t lo = a < b ? a : b, hi = a < b ? b : a;
        cv[t] = (std::uint64_t{lo} << 32) | hi;
        wv[t] = w;
      });
  sort_by_key(policy, codes, weights);
  buffer<std::uint64_t, M> unique_codes(policy, pairs), sums(policy, pairs);
  const std::size_t u = reduce_by_key(policy, codes, weights, unique_codes, sums, plus{});
  // Drop self pairs (an instance meeting its own dilation).
  auto uc = unique_codes.view();
  auto us = sums.view();
  buffer<std::uint32_t, M> keep(policy, u);
  const std::size_t n = select_indices(policy, u, keep, [=] DISC_HD(std::uint32_t i) {
    return (uc[i] >> 32) != (uc[i] & 0xffffffffu) && us[i] != 0;
  });
  instance_adjacency<M> out{
      buffer<std::uint32_t, M>(policy, n), buffer<std::uint32_t, M>(policy, n),
      buffer<std::uint32_t, M>(policy, n), buffer<std::uint32_t, M>(policy, n), n};
  auto kp = keep.view();
  auto f = out.first.view();
  auto s = out.second.view();
  auto sh = out.shared.view();
  auto co = out.contacts.view();
  for_each_index(policy, n, [=] DISC_HD(std::size_t i) {
    const std::uint64_t c = uc[kp[i]], w = us[kp[i]];
    f[i] = static_cast<std::uint32_t>(c >> 32);
    s[i] = static_cast<std::uint32_t>(c & 0xffffffffu);
    sh[i] = static_cast<std::uint32_t>(w >> 32);
    co[i] = static_cast<std::uint32_t>((w & 0xffffffffu) / 2);  // each contact met from both sides
  });
  return out;
}

}  // namespace disc

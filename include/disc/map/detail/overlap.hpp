// Exact voxel overlap among a frame's nodes (active instances and new segments) as a sparse
// product: every node's sorted voxels become (voxel, node) pairs, one radix sort groups them by
// voxel, each voxel's owners emit their pairs, and a second sort counts the shared voxels of
// every co-owning pair. Work is O(voxels of the nodes + co-owned pairs), never a loop over pairs.
#pragma once

#include <disc/core.hpp>
#include <disc/core/detail/csr.hpp>
#include <disc/map/instance_map.hpp>

#include <cstdint>

namespace disc::detail {

/// The voxels of the frame's nodes: nodes [0, active.size()) are alive instances (ascending
/// ids), the next ones the frame's segments (CSR seg_offsets over seg_keys).
struct node_voxels {
  view<const std::uint32_t> active;
  view<const instance_record> records;
  view<const voxel_key> heap;
  view<const std::uint32_t> seg_begin;  ///< per segment node: first voxel in seg_keys
  view<const std::uint32_t> seg_count;  ///< per segment node: voxels
  view<const voxel_key> seg_keys;

  DISC_HD std::uint32_t nodes() const {
    return static_cast<std::uint32_t>(active.size() + seg_begin.size());
  }
  DISC_HD bool is_instance(std::uint32_t n) const { return n < active.size(); }
  DISC_HD std::uint32_t size(std::uint32_t n) const {
    return is_instance(n) ? records[active[n]].voxel_count : seg_count[n - active.size()];
  }
  DISC_HD voxel_key at(std::uint32_t n, std::uint32_t k) const {
    return is_instance(n) ? heap[records[active[n]].voxel_begin + k]
                          : seg_keys[seg_begin[n - active.size()] + k];
  }
};

/// Pairs of nodes (first < second) sharing at least one voxel, with the shared count.
template <memory_space M>
struct node_overlaps {
  buffer<std::uint64_t, M> pairs;   ///< first << 32 | second, ascending
  buffer<std::uint32_t, M> shared;  ///< voxels the two share
  std::size_t size = 0;
};

DISC_HD inline std::uint32_t pair_first(std::uint64_t p) {
  return static_cast<std::uint32_t>(p >> 32);
}
DISC_HD inline std::uint32_t pair_second(std::uint64_t p) {
  return static_cast<std::uint32_t>(p & 0xffffffffu);
}

/// Groups the nodes' (voxel, node) pairs by voxel; returns the run starts (runs + 1 entries) and
/// the owners sorted by (voxel, node).
template <class P, class M = memory_space_t<P>>
std::size_t owner_runs(const P& policy, const node_voxels& nv, buffer<std::uint32_t, M>& owners,
                       buffer<std::uint32_t, M>& run_start) {
  const std::uint32_t n = nv.nodes();
  buffer<std::uint32_t, M> offsets(policy, std::size_t{n} + 1);
  const std::size_t total = range_offsets(
      policy, n, [=] DISC_HD(std::size_t i) { return nv.size(static_cast<std::uint32_t>(i)); },
      offsets.view());
  buffer<std::uint64_t, M> keys(policy, total);
  owners = buffer<std::uint32_t, M>(policy, total);
  auto kv = keys.view();
  auto ov = owners.view();
  for_each_range_element(policy, offsets.view(), total,
                         [=] DISC_HD(std::uint32_t r, std::uint32_t k, std::size_t t) {
                           kv[t] = nv.at(r, k).bits;
                           ov[t] = r;
                         });
  sort_by_key(policy, keys, owners);  // stable: owners ascending within a voxel
  run_start = buffer<std::uint32_t, M>(policy, total + 1);
  const std::size_t runs = select_indices(policy, total, run_start, [=] DISC_HD(std::uint32_t j) {
    return j == 0 || kv[j] != kv[j - 1];
  });
  run_start.resize(policy, runs + 1);
  fill(policy, run_start.view().subview(runs, 1), static_cast<std::uint32_t>(total));
  return runs;
}

/// Every pair of nodes sharing a voxel, with the number of voxels shared.
template <class P, class M = memory_space_t<P>>
node_overlaps<M> overlap_pairs(const P& policy, const node_voxels& nv) {
  buffer<std::uint32_t, M> owners, run_start;
  const std::size_t runs = owner_runs(policy, nv, owners, run_start);
  auto rs = run_start.view();
  auto ov = owners.view();
  buffer<std::uint32_t, M> pair_offsets(policy, runs + 1);
  const std::size_t total = range_offsets(
      policy, runs,
      [=] DISC_HD(std::size_t r) {
        const std::uint32_t len = rs[r + 1] - rs[r];
        return len * (len - 1) / 2;
      },
      pair_offsets.view());
  buffer<std::uint64_t, M> codes(policy, total);
  auto cv = codes.view();
  for_each_range_element(policy, pair_offsets.view(), total,
                         [=] DISC_HD(std::uint32_t r, std::uint32_t k, std::size_t t) {
                           // k-th pair (i, j), i < j, of the run's owners in row-major order.
                           const std::uint32_t len = rs[r + 1] - rs[r];
                           std::uint32_t i = 0, row = len - 1;
                           while (k >= row) {
                             k -= row;
                             ++i;
                             --row;
                           }
                           const std::uint32_t a = ov[rs[r] + i], b = ov[rs[r] + i + 1 + k];
                           cv[t] = (std::uint64_t{a} << 32) | b;
                         });
  sort(policy, codes);
  node_overlaps<M> out{buffer<std::uint64_t, M>(policy, total),
                       buffer<std::uint32_t, M>(policy, total), 0};
  buffer<std::uint32_t, M> ones(policy, total);
  fill(policy, ones, 1u);
  out.size = reduce_by_key(policy, codes, ones, out.pairs, out.shared, plus{});
  out.pairs.resize(policy, out.size);
  out.shared.resize(policy, out.size);
  return out;
}

}  // namespace disc::detail

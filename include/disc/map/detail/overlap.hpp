// Exact voxel overlap among a frame's nodes (active instances and new segments) as a sparse
// product: every node's sorted voxels become (voxel, node) pairs, one radix sort groups them by
// voxel, each voxel's owners emit their pairs, and a second sort counts the shared voxels of
// every co-owning pair. Work is O(items + co-owned pairs), never a loop over pairs. The items are
// either every voxel of the nodes (finalize) or the frame's region of them (region.hpp).
#pragma once

#include <disc/core.hpp>
#include <disc/core/detail/csr.hpp>
#include <disc/core/detail/runs.hpp>
#include <disc/core/detail/sort_bits.hpp>
#include <disc/core/functional.hpp>
#include <disc/map/instance_map.hpp>

#include <cstdint>
#include <tuple>

namespace disc::detail {

/// The voxels of the frame's nodes: nodes [0, active.size()) are alive instances (ascending
/// ids), the next ones the frame's segments (CSR seg_offsets over seg_keys).
struct node_voxels {
  view<const std::uint32_t> active;
  view<const instance_record> records;
  view<const voxel_key> heap;
  view<const std::uint16_t> hits;       ///< parallel to heap
  view<const std::uint32_t> seg_begin;  ///< per segment node: first voxel in seg_keys
  view<const std::uint32_t> seg_count;  ///< per segment node: voxels
  view<const voxel_key> seg_keys;
  /// Per segment node: the union of its voxels' cubes. Optional: without it a segment's box is
  /// unknown (everything, see box).
  view<const aabb<float>> seg_boxes;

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
  /// A box that holds node n's voxels' cubes: the instance's record, the segment's box, or
  /// everything when segment boxes are not given.
  DISC_HD aabb<float> box(std::uint32_t n) const {
    if (is_instance(n)) return records[active[n]].box;
    if (seg_boxes.empty()) return everywhere();
    return seg_boxes[n - active.size()];
  }
  DISC_HD static aabb<float> everywhere() {
    const aabb<float> e = aabb<float>::empty();
    return {e.max, e.min};
  }
  /// The observations behind voxel k of node n: a segment is one.
  DISC_HD std::uint16_t hits_at(std::uint32_t n, std::uint32_t k) const {
    return is_instance(n) ? hits[records[active[n]].voxel_begin + k] : std::uint16_t{1};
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

/// The voxels of node i.
struct node_size {
  node_voxels nv;
  DISC_HD std::uint32_t operator()(std::size_t i) const {
    return nv.size(static_cast<std::uint32_t>(i));
  }
};

/// Item t: voxel k of node r.
struct node_item {
  node_voxels nv;
  view<std::uint64_t> keys;
  view<std::uint32_t> owners;
  DISC_HD void operator()(std::uint32_t r, std::uint32_t k, std::size_t t) const {
    keys[t] = nv.at(r, k).bits;
    owners[t] = r;
  }
};

/// Every voxel of every node as (voxel, node) items, sorted by voxel with owners ascending.
template <class P, class M = memory_space_t<P>>
void node_items(const P& policy, const node_voxels& nv, buffer<std::uint64_t, M>& keys,
                buffer<std::uint32_t, M>& owners) {
  const std::uint32_t n = nv.nodes();
  buffer<std::uint32_t, M> offsets(policy, std::size_t{n} + 1);
  const std::size_t total = range_offsets(policy, n, node_size{nv}, offsets.view());
  keys = buffer<std::uint64_t, M>(policy, total);
  owners = buffer<std::uint32_t, M>(policy, total);
  for_each_range_element(policy, offsets.view(), total, node_item{nv, keys.view(), owners.view()});
  sort_by_key(policy, keys, owners);  // stable: owners ascending within a voxel
}

/// The owner pairs of run r (from run_start[r] to run_start[r + 1]): len(len-1)/2, for the runs
/// below firsts[0].groups (counted on the device), 0 past them.
struct owner_pair_count {
  view<std::uint32_t> run_start;
  view<const first_counts> firsts;
  DISC_HD std::uint32_t operator()(std::size_t r) const {
    if (r >= firsts[0].groups) return 0;
    const std::uint32_t len = run_start[r + 1] - run_start[r];
    return len * (len - 1) / 2;
  }
};

/// A pair of nodes (a < b) as one sort key, a << bits | b, with bits the node indices' width:
/// 2 x bits radix bits where node_overlaps' a << 32 | b would take 32 + bits.
struct pair_code {
  int bits = 32;
  [[nodiscard]] DISC_HD std::uint64_t encode(std::uint32_t a, std::uint32_t b) const {
    return (std::uint64_t{a} << bits) | b;
  }
  [[nodiscard]] DISC_HD std::uint64_t decode(std::uint64_t c) const {
    return ((c >> bits) << 32) | (c & ((std::uint64_t{1} << bits) - 1));
  }
};

/// codes[t] = pair k of run r's owners, in row-major order of (i, j), i < j.
struct owner_pair_of {
  view<std::uint32_t> run_start;
  view<const std::uint32_t> owners;
  view<std::uint64_t> codes;
  pair_code code;
  DISC_HD void operator()(std::uint32_t r, std::uint32_t k, std::size_t t) const {
    const std::uint32_t len = run_start[r + 1] - run_start[r];
    std::uint32_t i = 0, row = len - 1;
    while (k >= row) {
      k -= row;
      ++i;
      --row;
    }
    const std::uint32_t a = owners[run_start[r] + i], b = owners[run_start[r] + i + 1 + k];
    codes[t] = code.encode(a, b);
  }
};

/// Items sorted by (voxel, node): the group is the voxel, the item the (voxel, node).
struct item_order {
  view<const std::uint64_t> keys;
  view<const std::uint32_t> owners;
  DISC_HD bool same_group(std::size_t i, std::size_t j) const { return keys[i] == keys[j]; }
  DISC_HD bool same_item(std::size_t i, std::size_t j) const {
    return keys[i] == keys[j] && owners[i] == owners[j];
  }
};

/// Writes the owner of sorted item i, where it is the first of its (voxel, node), to the slot
/// the scanned counts give it, and the voxels' runs over those slots (CSR, the end at i = n).
struct scatter_item_firsts {
  view<const std::uint32_t> owners;
  view<const first_counts> at;
  view<std::uint32_t> unique_owners;
  view<std::uint32_t> run_start;
  DISC_HD void operator()(std::size_t i) const {
    const first_counts a = at[i];
    if (i == owners.size()) {
      run_start[a.groups] = a.items;
      return;
    }
    const first_counts b = at[i + 1];
    if (b.items != a.items) unique_owners[a.items] = owners[i];
    if (b.groups != a.groups) run_start[a.groups] = a.items;
  }
};

/// pairs[r] and shared[r]: the pair of run r of the sorted codes and its length.
struct write_code_run {
  view<const std::uint64_t> codes;
  view<const std::uint32_t> start;
  view<std::uint64_t> pairs;
  view<std::uint32_t> shared;
  pair_code code;
  DISC_HD void operator()(std::size_t r) const {
    pairs[r] = code.decode(codes[start[r]]);
    shared[r] = start[r + 1] - start[r];
  }
};

/// Every pair of nodes sharing a voxel, with the number of voxels shared, from (voxel, node)
/// items sorted by voxel with owners ascending (an item may repeat); owners are below `nodes`.
/// Two waits for the device: the owner pairs (the distinct items and voxels stay on the device,
/// the buffers sized for every item), and the distinct pairs.
template <class P, class M = memory_space_t<P>>
node_overlaps<M> overlap_pairs(const P& policy, const buffer<std::uint64_t, M>& keys,
                               const buffer<std::uint32_t, M>& owners, std::uint32_t nodes) {
  const std::size_t items = keys.size();
  buffer<first_counts, M> at(policy, items + 1);
  count_firsts(policy, item_order{keys.view(), owners.view()}, items, at.view());
  buffer<std::uint32_t, M> unique_owners(policy, items), run_start(policy, items + 1);
  for_each_index(
      policy, items + 1,
      scatter_item_firsts{owners.view(), at.view(), unique_owners.view(), run_start.view()});
  auto rs = run_start.view();
  buffer<std::uint32_t, M> pair_offsets(policy, items + 1);
  range_offsets_known(policy, items, owner_pair_count{rs, at.view().subview(items, 1)},
                      pair_offsets.view());
  const std::size_t total = std::get<0>(read_each(policy, pair_offsets.view().subview(items, 1)));
  buffer<std::uint64_t, M> codes(policy, total);
  const pair_code code{key_bits_for(nodes > 0 ? nodes - 1 : 0)};
  for_each_range_element(policy, pair_offsets.view(), total,
                         owner_pair_of{rs, unique_owners.view(), codes.view(), code});
  sort_bits(policy, codes, 2 * code.bits);
  buffer<std::uint32_t, M> start(policy, total + 1);
  node_overlaps<M> out;
  out.size = run_offsets(policy, total, is_run_head<std::uint64_t>{codes.view()}, start.view());
  out.pairs = buffer<std::uint64_t, M>(policy, out.size);
  out.shared = buffer<std::uint32_t, M>(policy, out.size);
  for_each_index(
      policy, out.size,
      write_code_run{codes.view(), start.view(), out.pairs.view(), out.shared.view(), code});
  return out;
}

}  // namespace disc::detail

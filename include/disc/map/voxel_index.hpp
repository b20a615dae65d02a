// disc::voxel_index: the global voxel -> instances index of a map on the voxel hash, so "which
// instances own this voxel" is one lookup. Built from a map snapshot for queries and exports
// (O(map voxels)); integration never needs it, so a frame never pays for it.
#pragma once

#include <disc/core.hpp>
#include <disc/core/detail/csr.hpp>
#include <disc/core/functional.hpp>
#include <disc/hash/hash_map.hpp>
#include <disc/map/instance_map.hpp>

#include <cstdint>

namespace disc {

namespace detail {

/// The voxel count of instance ids[i].
struct voxel_count_of_id {
  view<const instance_record> records;
  view<const std::uint32_t> ids;
  DISC_HD std::uint32_t operator()(std::size_t i) const { return records[ids[i]].voxel_count; }
};

/// Entry t of the index: voxel k of instance ids[i] as (key bits, owner).
struct voxel_owner_entry {
  view<const instance_record> records;
  view<const voxel_key> heap;
  view<const std::uint32_t> ids;
  view<std::uint64_t> keys;
  view<std::uint32_t> owners;
  DISC_HD void operator()(std::uint32_t i, std::uint32_t k, std::size_t t) const {
    keys[t] = heap[records[ids[i]].voxel_begin + k].bits;
    owners[t] = ids[i];
  }
};

/// voxels[r] = the key of run r of the sorted entry keys (its first entry starts[r]).
struct run_voxel {
  view<voxel_key> voxels;
  view<std::uint64_t> keys;
  view<std::uint32_t> starts;
  DISC_HD void operator()(std::size_t r) const { voxels[r] = voxel_key{keys[starts[r]]}; }
};

/// The sorted unique voxels of the map's alive instances and their owners (CSR by voxel).
template <class P, class M>
void build_voxel_index(const P& policy, const instance_map<M>& map, buffer<voxel_key, M>& voxels,
                       buffer<std::uint32_t, M>& start, buffer<std::uint32_t, M>& owners) {
  const auto ids = map.alive_ids(policy);
  auto rec = map.records();
  auto heap = map.heap();
  auto iv = ids.view();
  buffer<std::uint32_t, M> offsets(policy, ids.size() + 1);
  const std::size_t total =
      detail::range_offsets(policy, ids.size(), voxel_count_of_id{rec, iv}, offsets.view());
  buffer<std::uint64_t, M> keys(policy, total);
  owners = buffer<std::uint32_t, M>(policy, total);
  auto kv = keys.view();
  auto ov = owners.view();
  detail::for_each_range_element(policy, offsets.view(), total,
                                 voxel_owner_entry{rec, heap, iv, kv, ov});
  sort_by_key(policy, keys, owners);  // stable: owners ascending within a voxel
  buffer<std::uint32_t, M> heads(policy, total + 1);
  const std::size_t u = select_indices(policy, total, heads, is_run_head<std::uint64_t>{kv});
  heads.resize(policy, u + 1);
  fill(policy, heads.view().subview(u, 1), static_cast<std::uint32_t>(total));
  start = std::move(heads);
  voxels = buffer<voxel_key, M>(policy, u);
  auto vv = voxels.view();
  auto sv = start.view();
  for_each_index(policy, u, run_voxel{vv, kv, sv});
}

}  // namespace detail

/// Every occupied voxel of a map's alive instances with the instances that own it (ascending).
template <memory_space M>
class voxel_index {
 public:
  static constexpr std::uint32_t none = instance_record::none;
  using map_type = hash_map<voxel_key, std::uint32_t, M>;

  /// The index of `map` as it is now.
  template <policy_for<M> P>
  voxel_index(const P& policy, const instance_map<M>& map)
      : voxel_size_(map.voxel_size()), voxels_(policy, 0), table_(policy, 0) {
    detail::build_voxel_index(policy, map, voxels_, start_, owners_);
    buffer<std::uint32_t, M> runs(policy, voxels_.size());
    sequence(policy, runs, 0u);
    table_ = map_type(policy, voxels_.size());
    table_.insert(policy, voxels_, runs);
  }

  /// Distinct occupied voxels.
  [[nodiscard]] std::size_t size() const noexcept { return voxels_.size(); }
  [[nodiscard]] float voxel_size() const noexcept { return voxel_size_; }
  /// The voxels, ascending by key.
  [[nodiscard]] view<const voxel_key> voxels() const noexcept { return voxels_.view(); }
  /// Voxel r's owners are owners()[starts()[r], starts()[r + 1]).
  [[nodiscard]] view<const std::uint32_t> starts() const noexcept { return start_.view(); }
  [[nodiscard]] view<const std::uint32_t> owners() const noexcept { return owners_.view(); }

  /// Trivially copyable lookup for kernels: the run of a voxel, or none.
  struct ref_type {
    typename map_type::ref_type table;
    view<const std::uint32_t> start;
    view<const std::uint32_t> owners;
    /// Owners of `key` as [begin, end) into owners (begin == end when unoccupied).
    DISC_HD void owners_of(voxel_key key, std::uint32_t& begin, std::uint32_t& end) const {
      const std::uint32_t r = table.find_unsynchronized(key);
      begin = end = 0;
      if (r == table.sentinels().empty_value) return;
      begin = start[r];
      end = start[r + 1];
    }
  };
  [[nodiscard]] ref_type ref() const noexcept {
    return {table_.ref(), start_.view(), owners_.view()};
  }

 private:
  float voxel_size_ = 0;
  buffer<voxel_key, M> voxels_;
  buffer<std::uint32_t, M> start_, owners_;
  map_type table_;
};

}  // namespace disc

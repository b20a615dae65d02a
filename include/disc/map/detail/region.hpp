// The frame's region of an active instance: its voxels inside the boxes of the segments the broad
// phase paired it with. The exact overlap reads only these, so a wall or floor that stays active
// for hundreds of frames costs what the frame sees of it, not its whole voxel set.
//
// An instance's voxels are sorted by key, which orders them by (x, y, z): for one x the voxels
// with y in [y0, y1] form one contiguous run, found by two binary searches, and only its z
// coordinates still need a test. A (segment, instance) pair therefore costs one such search per
// x of the two boxes' intersection plus the voxels of those runs.
#pragma once

#include <disc/core.hpp>
#include <disc/core/detail/csr.hpp>
#include <disc/core/detail/sorted_search.hpp>
#include <disc/map/detail/overlap.hpp>
#include <disc/map/instance_map.hpp>

#include <cmath>
#include <cstdint>

namespace disc::detail {

/// The voxel coordinates [lo, hi] (inclusive) of a box that is a union of whole voxel cubes, as
/// instance and segment boxes are: its faces lie at k * size up to rounding, which the nearest
/// integer removes.
struct voxel_range {
  std::int32_t lo[3] = {0, 0, 0}, hi[3] = {-1, -1, -1};

  DISC_HD static voxel_range of(const aabb<float>& b, float size) {
    const float mn[3] = {b.min.x, b.min.y, b.min.z}, mx[3] = {b.max.x, b.max.y, b.max.z};
    voxel_range r;
    for (int a = 0; a < 3; ++a) {
      r.lo[a] = static_cast<std::int32_t>(std::floor(mn[a] / size + 0.5f));
      r.hi[a] = static_cast<std::int32_t>(std::floor(mx[a] / size + 0.5f)) - 1;
    }
    return r;
  }
  DISC_HD voxel_range operator&(const voxel_range& o) const {
    voxel_range r;
    for (int a = 0; a < 3; ++a) {
      r.lo[a] = lo[a] > o.lo[a] ? lo[a] : o.lo[a];
      r.hi[a] = hi[a] < o.hi[a] ? hi[a] : o.hi[a];
    }
    return r;
  }
  DISC_HD bool empty() const { return hi[0] < lo[0] || hi[1] < lo[1] || hi[2] < lo[2]; }
  /// The x columns of the range: 0 when empty.
  DISC_HD std::uint32_t slabs() const {
    return empty() ? 0u : static_cast<std::uint32_t>(hi[0] - lo[0] + 1);
  }
};

/// (instance, segment) pairs of the broad phase, as instance << 32 | segment, ascending: so the
/// pairs of one instance are adjacent and instances come in ascending order.
struct region_pairs {
  view<const std::uint64_t> pairs;
  view<const aabb<float>> segment_boxes;
  view<const instance_record> rec;
  view<const voxel_key> heap;
  float voxel_size = 0;

  DISC_HD std::uint32_t instance(std::size_t p) const {
    return static_cast<std::uint32_t>(pairs[p] >> 32);
  }
  DISC_HD voxel_range range(std::size_t p) const {
    const auto s = static_cast<std::uint32_t>(pairs[p] & 0xffffffffu);
    return voxel_range::of(segment_boxes[s], voxel_size)
           & voxel_range::of(rec[instance(p)].box, voxel_size);
  }
  /// Calls emit(key) for the voxels of pair p's instance in slab x = range.lo[0] + k of the
  /// intersection of the two boxes, ascending.
  template <class Emit>
  DISC_HD void visit(std::size_t p, std::uint32_t k, Emit&& emit) const {
    const voxel_range r = range(p);
    const std::int32_t x = r.lo[0] + static_cast<std::int32_t>(k);
    const instance_record& ir = rec[instance(p)];
    const auto own = heap.subview(ir.voxel_begin, ir.voxel_count);
    const std::size_t b = lower_bound_index(own, voxel_key::pack(x, r.lo[1], r.lo[2]));
    const std::size_t e = lower_bound_index(
        own, voxel_key{voxel_key::pack(x, r.hi[1], voxel_key::max_coordinate).bits + 1});
    for (std::size_t i = b; i < e; ++i) {
      const std::int32_t z = own[i].z();
      if (z >= r.lo[2] && z <= r.hi[2]) emit(own[i]);
    }
  }
};

/// The x slabs of pair p's box intersection.
struct region_slab_count {
  region_pairs rp;
  DISC_HD std::uint32_t operator()(std::size_t p) const { return rp.range(p).slabs(); }
};

/// at[t] = the voxels of slab t (of the CSR slab offsets `so`), 0 for the entry past the last.
struct count_slab_voxels {
  region_pairs rp;
  view<const std::uint32_t> so;
  view<std::uint32_t> at;
  std::size_t slabs;
  DISC_HD void operator()(std::size_t t) const {
    std::uint32_t c = 0;
    if (t < slabs) {
      const std::uint32_t p = segment_of(so, static_cast<std::int64_t>(t));
      rp.visit(p, static_cast<std::uint32_t>(t - so[p]), [&](voxel_key) { ++c; });
    }
    at[t] = c;
  }
};

/// Writes the voxels of slab k of pair p as (key, instance) from position at[t] on.
struct write_slab_voxels {
  region_pairs rp;
  view<std::uint32_t> at;
  view<std::uint64_t> keys;
  view<std::uint32_t> owners;
  DISC_HD void operator()(std::uint32_t p, std::uint32_t k, std::size_t t) const {
    std::uint32_t w = at[t];
    const std::uint32_t id = rp.instance(p);
    rp.visit(p, k, [&](voxel_key key) {
      keys[w] = key.bits;
      owners[w++] = id;
    });
  }
};

/// The pairs' instance voxels inside their paired boxes as (voxel, instance id), unsorted and
/// possibly repeated (a voxel inside two boxes of the same instance), written after `reserve`
/// free leading entries that the caller fills.
template <class P, class M = memory_space_t<P>>
void region_voxels(const P& policy, const region_pairs& rp, std::size_t reserve,
                   std::size_t trailing, buffer<std::uint64_t, M>& keys,
                   buffer<std::uint32_t, M>& owners) {
  buffer<std::uint32_t, M> slab_offsets(policy, rp.pairs.size() + 1);
  const std::size_t slabs =
      range_offsets(policy, rp.pairs.size(), region_slab_count{rp}, slab_offsets.view());
  buffer<std::uint32_t, M> at(policy, slabs + 1);
  const view<const std::uint32_t> so = slab_offsets.view();
  auto av = at.view();
  for_each_index(policy, slabs + 1, count_slab_voxels{rp, so, av, slabs});
  exclusive_scan(policy, at, at, 0u);
  const std::size_t inside = to_host(policy, av.subview(slabs, 1))[0];
  keys = buffer<std::uint64_t, M>(policy, reserve + inside + trailing);
  owners = buffer<std::uint32_t, M>(policy, reserve + inside + trailing);
  for_each_range_element(policy, so, slabs,
                         write_slab_voxels{rp, av, keys.view().subview(reserve, inside),
                                           owners.view().subview(reserve, inside)});
}

/// The voxels of segment s (segment node nv.active.size() + s).
struct segment_node_size {
  node_voxels nv;
  DISC_HD std::uint32_t operator()(std::size_t s) const { return nv.seg_count[s]; }
};

/// Item i's owner, an instance id, becomes its node: the id's rank in `active`.
struct instance_to_node {
  view<const std::uint32_t> active;
  view<std::uint32_t> owners;
  DISC_HD void operator()(std::size_t i) const { owners[i] = lower_index(active, owners[i]); }
};

/// Item inside + t: voxel k of segment node a + s.
struct segment_item {
  node_voxels nv;
  std::uint32_t a;
  std::size_t inside;
  view<std::uint64_t> keys;
  view<std::uint32_t> owners;
  DISC_HD void operator()(std::uint32_t s, std::uint32_t k, std::size_t t) const {
    keys[inside + t] = nv.at(a + s, k).bits;
    owners[inside + t] = a + s;
  }
};

/// Whether sorted item j is the first of its (voxel, node).
struct is_unique_item {
  view<std::uint64_t> keys;
  view<std::uint32_t> owners;
  DISC_HD bool operator()(std::uint32_t j) const {
    return j == 0 || keys[j] != keys[j - 1] || owners[j] != owners[j - 1];
  }
};

/// The (voxel, node) items of the frame's overlap: every active instance's voxels inside its
/// paired segments' boxes (node = its rank in nv.active), then every segment node's voxels,
/// sorted by voxel with owners ascending and unique within a voxel.
template <class P, class M = memory_space_t<P>>
void region_items(const P& policy, const region_pairs& rp, const node_voxels& nv,
                  buffer<std::uint64_t, M>& keys, buffer<std::uint32_t, M>& owners) {
  const auto a = static_cast<std::uint32_t>(nv.active.size());
  buffer<std::uint32_t, M> seg_offsets(policy, nv.seg_begin.size() + 1);
  const std::size_t seg_total =
      range_offsets(policy, nv.seg_begin.size(), segment_node_size{nv}, seg_offsets.view());
  region_voxels(policy, rp, 0, seg_total, keys, owners);
  const std::size_t inside = keys.size() - seg_total;
  auto kv = keys.view();
  auto ov = owners.view();
  for_each_index(policy, inside, instance_to_node{nv.active, ov});
  for_each_range_element(policy, seg_offsets.view(), seg_total,
                         segment_item{nv, a, inside, kv, ov});
  sort_by_key(policy, keys, owners);  // stable: owners stay ascending within a voxel
  buffer<std::uint32_t, M> keep(policy, keys.size());
  const std::size_t u = select_indices(policy, keys.size(), keep, is_unique_item{kv, ov});
  if (u == keys.size()) return;
  buffer<std::uint64_t, M> k2(policy, u);
  buffer<std::uint32_t, M> o2(policy, u);
  gather(policy, keep.view().first(u), keys, k2);
  gather(policy, keep.view().first(u), owners, o2);
  keys = std::move(k2);
  owners = std::move(o2);
}

}  // namespace disc::detail

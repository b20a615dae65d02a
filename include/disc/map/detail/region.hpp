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
#include <disc/core/detail/sort_bits.hpp>
#include <disc/core/detail/sorted_search.hpp>
#include <disc/map/detail/overlap.hpp>
#include <disc/map/instance_map.hpp>
#include <disc/voxel/detail/voxelize_impl.hpp>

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

/// One x slab of a (segment, instance) pair: `count` heap voxels from `begin` (the instance's
/// voxels at that x with y in range), of which those with z in [zlo, zhi] are inside.
struct slab_run {
  std::uint32_t begin = 0, count = 0;
  std::int32_t zlo = 0, zhi = -1;
  std::uint32_t id = 0;  ///< the instance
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
  /// Slab x = range.lo[0] + k of pair p's box intersection: the heap run of the instance's
  /// voxels at that x with y in range (all z), and the z range a voxel of the run must be in.
  DISC_HD slab_run slab(std::size_t p, std::uint32_t k) const {
    const voxel_range r = range(p);
    const std::int32_t x = r.lo[0] + static_cast<std::int32_t>(k);
    const instance_record& ir = rec[instance(p)];
    const auto own = heap.subview(ir.voxel_begin, ir.voxel_count);
    std::size_t b = 0, e = 0;
    lower_bound_pair(own, voxel_key::pack(x, r.lo[1], r.lo[2]),
                     voxel_key{voxel_key::pack(x, r.hi[1], voxel_key::max_coordinate).bits + 1}, b,
                     e);
    return {ir.voxel_begin + static_cast<std::uint32_t>(b), static_cast<std::uint32_t>(e - b),
            r.lo[2], r.hi[2], instance(p)};
  }
};

/// The x slabs of pair p's box intersection.
struct region_slab_count {
  region_pairs rp;
  DISC_HD std::uint32_t operator()(std::size_t p) const { return rp.range(p).slabs(); }
};

/// runs[t] = slab t (of the CSR slab offsets `so`, whose last entry is the slab total, read on
/// the device); len[t] = its run's length, 0 past the last (and past `runs`, which a caller that
/// sized it by a bound checks afterwards).
struct write_slab_run {
  region_pairs rp;
  view<const std::uint32_t> so;
  view<slab_run> runs;
  view<std::uint32_t> len;
  DISC_HD void operator()(std::size_t t) const {
    if (t >= so[so.size() - 1] || t >= runs.size()) {
      len[t] = 0;
      return;
    }
    const std::uint32_t p = segment_of(so, static_cast<std::int64_t>(t));
    runs[t] = rp.slab(p, static_cast<std::uint32_t>(t - so[p]));
    len[t] = runs[t].count;
  }
};

/// How region items name their voxels: by frame code when the frame's voxel bounds fit 32 bits
/// (every item lies in them: segment voxels are the frame's, and an instance voxel is inside a
/// segment's box), so their sort takes about half the radix passes; else by key. Both order
/// voxels alike (x, then y, then z), and equal names mean equal voxels.
struct region_coder {
  bool framed = false;
  frame_key_code code{};
  int bits = 64;  ///< radix bits of every name
  /// The x columns of the frame's voxel bounds, which bound a pair's slabs (a segment's box lies
  /// in them); 0 when unknown.
  std::uint32_t slab_bound = 0;

  /// The coder for frame voxel bounds [lo, hi] (empty when hi < lo).
  static region_coder of(vec3<std::int32_t> lo, vec3<std::int32_t> hi) {
    region_coder c;
    if (hi.x >= lo.x) c.slab_bound = static_cast<std::uint32_t>(std::int64_t{hi.x} - lo.x + 1);
    if (!frame_key_code::fits(lo, hi)) return c;
    c.framed = true;
    c.code = {lo, std::uint32_t(hi.y - lo.y + 1), std::uint32_t(hi.z - lo.z + 1)};
    c.bits = key_bits_for(std::uint64_t(hi.x - lo.x + 1) * c.code.ny * c.code.nz - 1);
    return c;
  }
  [[nodiscard]] DISC_HD std::uint64_t name(voxel_key k) const {
    return framed ? std::uint64_t{code.encode(k)} : k.bits;
  }
};

/// The most slabs region_voxels sizes by bound without reading their count (about 20 MB).
inline constexpr std::size_t max_unread_slabs = std::size_t{1} << 20;

/// Voxel k of slab t's run, and whether it lies in the slab's z range.
struct slab_voxel {
  view<const slab_run> runs;
  view<const voxel_key> heap;
  DISC_HD bool inside(std::uint32_t t, std::uint32_t k, voxel_key& key) const {
    key = heap[runs[t].begin + k];
    const std::int32_t z = key.z();
    return z >= runs[t].zlo && z <= runs[t].zhi;
  }
};

/// flag[c] = 1 when candidate c (voxel k of slab t's run) is inside.
struct flag_slab_voxel {
  slab_voxel sv;
  view<std::uint32_t> flag;
  DISC_HD void operator()(std::uint32_t t, std::uint32_t k, std::size_t c) const {
    voxel_key key;
    flag[c] = sv.inside(t, k, key) ? 1u : 0u;
  }
};

/// Writes candidate c, when inside, as (voxel name, instance) at its rank pos[c] among those
/// inside.
struct write_slab_voxel {
  slab_voxel sv;
  region_coder coder;
  view<const std::uint32_t> pos;
  view<std::uint64_t> keys;
  view<std::uint32_t> owners;
  DISC_HD void operator()(std::uint32_t t, std::uint32_t k, std::size_t c) const {
    voxel_key key;
    if (!sv.inside(t, k, key)) return;
    keys[pos[c]] = coder.name(key);
    owners[pos[c]] = sv.runs[t].id;
  }
};

/// The pairs' instance voxels inside their paired boxes as (voxel name, instance id), unsorted and
/// possibly repeated (a voxel inside two boxes of the same instance), written after `reserve`
/// free leading entries that the caller fills. Ordered by pair, slab, then heap position.
/// One thread per candidate voxel (every voxel of a slab's run), not per slab: slab runs range
/// from one voxel to thousands (a floor), and a thread per slab both stalls its warp on the long
/// ones and writes 32 scattered streams per warp (4x the time of the same loop that only counts,
/// on an H100).
template <class P, class M = memory_space_t<P>>
void region_voxels(const P& policy, const region_pairs& rp, const region_coder& coder,
                   std::size_t reserve, std::size_t trailing, buffer<std::uint64_t, M>& keys,
                   buffer<std::uint32_t, M>& owners) {
  const std::size_t pairs = rp.pairs.size();
  buffer<std::uint32_t, M> slab_offsets(policy, pairs + 1);
  // Slabs sized by the frame's bound need no wait for their count; a bound far past any real
  // frame's (pathological boxes) reads the count instead.
  const std::size_t bound = std::size_t{coder.slab_bound} * pairs;
  std::size_t slabs = bound;
  if (coder.slab_bound > 0 && bound <= max_unread_slabs)
    range_offsets_known(policy, pairs, region_slab_count{rp}, slab_offsets.view());
  else
    slabs = range_offsets(policy, pairs, region_slab_count{rp}, slab_offsets.view());
  buffer<slab_run, M> runs(policy, slabs);
  buffer<std::uint32_t, M> co(policy, slabs + 1);
  for_each_index(policy, slabs + 1,
                 write_slab_run{rp, slab_offsets.view(), runs.view(), co.view()});
  exclusive_scan(policy, co, co, 0u);
  const auto [candidates, total] =
      read_each(policy, co.view().subview(slabs, 1), slab_offsets.view().subview(pairs, 1));
  require(total <= slabs, "disc::detail::region_voxels",
          "a pair's box leaves the frame's voxel bounds (" + std::to_string(total) + " slabs for "
              + std::to_string(slabs) + ")");
  const slab_voxel sv{runs.view(), rp.heap};
  buffer<std::uint32_t, M> pos(policy, candidates + 1);
  fill(policy, pos.view().subview(candidates, 1), 0u);
  for_each_range_element(policy, co.view(), candidates, flag_slab_voxel{sv, pos.view()});
  exclusive_scan(policy, pos, pos, 0u);
  const std::size_t inside = to_host(policy, pos.view().subview(candidates, 1))[0];
  keys = buffer<std::uint64_t, M>(policy, reserve + inside + trailing);
  owners = buffer<std::uint32_t, M>(policy, reserve + inside + trailing);
  for_each_range_element(
      policy, co.view(), candidates,
      write_slab_voxel{sv, coder, pos.view(), keys.view().subview(reserve, inside),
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
  region_coder coder;
  std::uint32_t a;
  std::size_t inside;
  view<std::uint64_t> keys;
  view<std::uint32_t> owners;
  DISC_HD void operator()(std::uint32_t s, std::uint32_t k, std::size_t t) const {
    keys[inside + t] = coder.name(nv.at(a + s, k));
    owners[inside + t] = a + s;
  }
};

/// The (voxel, node) items of the frame's overlap: every active instance's voxels inside its
/// paired segments' boxes (node = its rank in nv.active), then every segment node's voxels
/// (seg_total of them), named by `coder`, sorted by voxel with owners ascending. An instance
/// voxel inside two of its pairs' boxes repeats: overlap_pairs counts it once, in the scan that
/// finds the voxels' runs, so no compaction (and no wait) is spent on it here.
template <class P, class M = memory_space_t<P>>
void region_items(const P& policy, const region_pairs& rp, const node_voxels& nv,
                  std::size_t seg_total, const region_coder& coder, buffer<std::uint64_t, M>& keys,
                  buffer<std::uint32_t, M>& owners) {
  const auto a = static_cast<std::uint32_t>(nv.active.size());
  buffer<std::uint32_t, M> seg_offsets(policy, nv.seg_begin.size() + 1);
  range_offsets_known(policy, nv.seg_begin.size(), segment_node_size{nv}, seg_offsets.view());
  region_voxels(policy, rp, coder, 0, seg_total, keys, owners);
  const std::size_t inside = keys.size() - seg_total;
  auto kv = keys.view();
  auto ov = owners.view();
  for_each_index(policy, inside, instance_to_node{nv.active, ov});
  for_each_range_element(policy, seg_offsets.view(), seg_total,
                         segment_item{nv, coder, a, inside, kv, ov});
  // Stable: owners stay ascending within a voxel.
  sort_by_key_bits(policy, keys, owners, coder.bits);
}

}  // namespace disc::detail

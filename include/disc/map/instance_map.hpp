// disc::instance_map: the object layer of the scene graph. Per instance: its sorted voxel set,
// box, DINO tracking descriptor and CLIP feature (feature banks), observation count and the
// frames it was first and last seen; merged instances keep their id and point to their
// survivor.
//
// Voxel sets live in one append-only heap: an instance that changes gets its new sorted set
// written at the end of the heap and its old range becomes garbage, reclaimed by a compaction
// when garbage exceeds the live voxels. A frame therefore rewrites only the instances it
// touches (amortised O(touched voxels)), never the whole map. Beside every heap voxel lies its hit
// count (the observations that contained it), so that finalize can tell surfaces from noise.
#pragma once

#include <disc/core.hpp>
#include <disc/core/detail/csr.hpp>
#include <disc/features/feature_bank.hpp>
#include <disc/features/fusion.hpp>
#include <disc/spatial/aabb.hpp>
#include <disc/voxel/voxel_key.hpp>

#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

namespace disc {

/// One instance of the map. Trivially copyable: kernels read and write records in place.
struct instance_record {
  static constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
  std::uint32_t voxel_begin = 0;           ///< first voxel in the heap
  std::uint32_t voxel_count = 0;           ///< voxels, sorted ascending from voxel_begin
  aabb<float> box = aabb<float>::empty();  ///< union of the voxels' cubes
  std::uint32_t observations = 0;          ///< segments absorbed (merges add up)
  std::uint32_t first_frame = 0;           ///< frame index of the first observation
  std::uint32_t last_frame = 0;            ///< frame index of the latest observation
  std::uint32_t parent = none;             ///< itself while alive; the survivor after a merge
  std::uint32_t alive = 0;                 ///< 1 while the instance is in the map
};

namespace detail {
/// Whether record i is alive: the predicate of instance_map::alive_ids.
struct is_alive {
  view<const instance_record> records;
  DISC_HD bool operator()(std::uint32_t i) const { return records[i].alive != 0; }
};

/// Whether id i exists (is below the map's size `size`): the filter of instance_map::save_state.
struct is_existing_id {
  std::size_t size;
  DISC_HD bool operator()(std::uint32_t i) const { return i < size; }
};

/// The heap slots record i keeps through instance_map::compact: its voxels while alive, else 0.
struct live_voxel_count {
  view<instance_record> records;
  DISC_HD std::uint32_t operator()(std::size_t i) const {
    return records[i].alive ? records[i].voxel_count : 0u;
  }
};

/// Copies voxel k of alive record i and its hit count to slot t of the compacted heap.
struct copy_live_voxel {
  view<instance_record> records;
  view<voxel_key> heap;
  view<std::uint16_t> hits;
  view<voxel_key> fresh_heap;
  view<std::uint16_t> fresh_hits;
  DISC_HD void operator()(std::uint32_t i, std::uint32_t k, std::size_t t) const {
    fresh_heap[t] = heap[records[i].voxel_begin + k];
    fresh_hits[t] = hits[records[i].voxel_begin + k];
  }
};

/// Points alive record i at its range starts[i] of the compacted heap.
struct move_live_range {
  view<instance_record> records;
  view<std::uint32_t> starts;
  DISC_HD void operator()(std::size_t i) const {
    if (records[i].alive) records[i].voxel_begin = starts[i];
  }
};
}  // namespace detail

/// The instances of a map in memory space M; ids are dense and never reused. Move-only.
template <memory_space M>
class instance_map {
 public:
  using memory_space = M;
  static constexpr std::uint32_t none = instance_record::none;

  instance_map() = default;
  /// An empty map of `voxel_size` voxels whose DINO descriptors and CLIP features have the given
  /// channel counts. Throws disc::error for a voxel size that is not positive and finite or zero
  /// channels.
  template <policy_for<M> P>
  instance_map(const P& policy, float voxel_size, std::uint32_t dino_channels,
               std::uint32_t clip_channels)
      : records_(policy, 0),
        heap_(policy, 0),
        hits_(policy, 0),
        dino_(policy, dino_channels),
        clip_(policy, clip_channels),
        colour_(policy, 3),
        voxel_size_(voxel_size) {
    require(std::isfinite(voxel_size) && voxel_size > 0, "disc::instance_map",
            "voxel size must be positive and finite, got " + std::to_string(voxel_size));
  }

  /// Instances ever created (alive or merged): ids are [0, size()).
  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  /// Instances currently in the map.
  [[nodiscard]] std::size_t alive_count() const noexcept { return alive_; }
  [[nodiscard]] float voxel_size() const noexcept { return voxel_size_; }
  /// Voxels of all alive instances (a voxel shared by two instances counts twice).
  [[nodiscard]] std::size_t voxel_count() const noexcept { return live_voxels_; }
  /// Heap slots in use, live and garbage.
  [[nodiscard]] std::size_t heap_used() const noexcept { return heap_used_; }

  /// Records of every id; valid until the next mutating call.
  [[nodiscard]] view<const instance_record> records() const noexcept {
    return records_.view().first(size_);
  }
  /// The voxel heap; an instance's voxels are heap()[voxel_begin, voxel_begin + voxel_count).
  [[nodiscard]] view<const voxel_key> heap() const noexcept {
    return heap_.view().first(heap_used_);
  }
  /// Per heap voxel, the segments (observations) whose voxel set contained heap()[k], summed
  /// over merges and saturating at 65535; parallel to heap().
  [[nodiscard]] view<const std::uint16_t> hits() const noexcept {
    return hits_.view().first(heap_used_);
  }
  /// DINO tracking descriptors, one row per id.
  [[nodiscard]] const feature_bank<M>& dino() const noexcept { return dino_; }
  /// CLIP features with their view quality, one row per id.
  [[nodiscard]] const feature_bank<M>& clip() const noexcept { return clip_; }
  /// Mean observed colour (RGB in [0, 1]) per id, weighted by mask pixels; weight 0 for an
  /// instance never seen in a frame with a colour image.
  [[nodiscard]] const feature_bank<M>& colour() const noexcept { return colour_; }

  /// The record of `id` (host copy). Throws disc::error for id >= size().
  template <policy_for<M> P>
  instance_record record(const P& policy, std::uint32_t id) const {
    check_id(id, "disc::instance_map::record");
    return to_host(policy, records_.view().subview(id, 1))[0];
  }
  /// The alive survivor that `id` was merged into (id itself while alive, none once dropped).
  template <policy_for<M> P>
  std::uint32_t resolve(const P& policy, std::uint32_t id) const {
    check_id(id, "disc::instance_map::resolve");
    for (std::size_t hops = 0; hops <= size_; ++hops) {
      const instance_record r = record(policy, id);
      if (r.alive) return id;
      if (r.parent == none || r.parent == id) return none;
      id = r.parent;
    }
    throw error("disc::instance_map::resolve", "internal: a cycle of merged instances");
  }
  /// The sorted voxels of `id` (host copy; empty once merged or dropped).
  template <policy_for<M> P>
  std::vector<voxel_key> voxels_of(const P& policy, std::uint32_t id) const {
    return range_of(policy, id, heap_.view());
  }
  /// The hit counts of voxels_of(policy, id), in the same order (host copy).
  template <policy_for<M> P>
  std::vector<std::uint16_t> hits_of(const P& policy, std::uint32_t id) const {
    return range_of(policy, id, hits_.view());
  }
  /// Ids of the alive instances, ascending (in the policy's memory).
  template <policy_for<M> P>
  buffer<std::uint32_t, M> alive_ids(const P& policy) const {
    buffer<std::uint32_t, M> ids(policy, size_);
    // A named functor, not a __host__ __device__ lambda: nvcc keeps such a lambda's host-side
    // call pointer per translation unit, and a program whose several .cu files instantiate this
    // function called a null pointer (seen on an H200 in finalize; docs/gpu-testing.md).
    const std::size_t n = select_indices(policy, size_, ids, detail::is_alive{records()});
    ids.resize(policy, n);
    return ids;
  }

  // The mutating interface below is what disc::mapper composes; a custom mapper may use it too.

  /// Makes room for `instances` more ids and `voxels` more heap slots, compacting the heap first
  /// when its garbage exceeds the live voxels. Throws disc::error on allocation failure or when
  /// the heap would pass 2^32 - 1 slots (map unchanged).
  template <policy_for<M> P>
  void reserve_more(const P& policy, std::size_t instances, std::size_t voxels) {
    if (heap_used_ + voxels > heap_.size() && heap_used_ - live_voxels_ > live_voxels_)
      compact(policy);
    reserve_in_place(policy, instances, voxels);
  }
  /// reserve_more without the compaction: every voxel keeps its heap position, so a saved_state
  /// taken before stays valid (room for a change made inside a transaction).
  template <policy_for<M> P>
  void reserve_in_place(const P& policy, std::size_t instances, std::size_t voxels) {
    constexpr const char* where = "disc::instance_map";
    require(size_ + instances < none, where, "at most 2^32 - 2 instances");
    require(heap_used_ + voxels < none, where, "the voxel heap would pass 2^32 - 1 voxels");
    grow(policy, records_, size_ + instances, size_);
    grow(policy, heap_, heap_used_ + voxels, heap_used_);
    const std::size_t had = hits_.size();
    grow(policy, hits_, heap_.size(), had);  // all initialised (filled below)
    // A custom mapper written before hit counts existed fills only the keys: theirs read 1.
    fill(policy, hits_.view().subview(had, hits_.size() - had), std::uint16_t{1});
  }
  /// Writable records (capacity: size() + what reserve_more added), heap and hit counts; whoever
  /// writes heap slots writes their hits too.
  view<instance_record> records_storage() noexcept { return records_.view(); }
  view<voxel_key> heap_storage() noexcept { return heap_.view(); }
  view<std::uint16_t> hits_storage() noexcept { return hits_.view(); }
  feature_bank<M>& dino_storage() noexcept { return dino_; }
  feature_bank<M>& clip_storage() noexcept { return clip_; }
  feature_bank<M>& colour_storage() noexcept { return colour_; }
  /// Commits counters after a kernel wrote records [0, new_size) and heap [0, new_heap_used).
  void commit(std::size_t new_size, std::size_t new_heap_used, std::size_t alive,
              std::size_t live_voxels) noexcept {
    size_ = new_size;
    heap_used_ = new_heap_used;
    alive_ = alive;
    live_voxels_ = live_voxels;
  }

  /// What a failed update needs to undo itself: the records and bank rows of the ids it may
  /// change, and the counters. Take it after reserve_more (which may move the heap).
  struct saved_state {
    buffer<std::uint32_t, M> ids;
    buffer<instance_record, M> records;
    typename feature_bank<M>::saved_rows dino, clip, colour;
    std::size_t size = 0, alive = 0, heap_used = 0, live_voxels = 0;
  };
  /// Saves the state of `ids` (those below size()). Throws disc::error on allocation failure
  /// (map unchanged either way).
  template <policy_for<M> P>
  saved_state save_state(const P& policy, view<const std::uint32_t> ids) const {
    buffer<std::uint32_t, M> existing(policy, ids.size());
    existing.resize(policy, copy_if(policy, ids, existing, detail::is_existing_id{size_}));
    return save_state(policy, unchecked, existing.view());
  }
  /// save_state of `ids` that are all below size() (see disc::unchecked_t): no filtering pass.
  template <policy_for<M> P>
  saved_state save_state(const P& policy, unchecked_t, view<const std::uint32_t> ids) const {
    saved_state s{buffer<std::uint32_t, M>(policy, ids.size()),
                  {},
                  {},
                  {},
                  {},
                  size_,
                  alive_,
                  heap_used_,
                  live_voxels_};
    copy(policy, ids, s.ids);
    s.records = buffer<instance_record, M>(policy, s.ids.size());
    gather(policy, s.ids.view(), records(), s.records);
    // The ids are below size(), so below a bank's size too when it has a row per id: no filter.
    const auto rows_of = [&](const feature_bank<M>& bank) {
      return bank.size() == size_ ? bank.save_rows(policy, unchecked, s.ids.view())
                                  : bank.save_rows(policy, s.ids.view());
    };
    s.dino = rows_of(dino_);
    s.clip = rows_of(clip_);
    s.colour = rows_of(colour_);
    return s;
  }
  /// Returns to a saved state; allocates nothing. Voxels (and hits) written past the saved heap
  /// end are garbage again.
  template <policy_for<M> P>
  void restore_state(const P& policy, const saved_state& s) {
    scatter(policy, s.records, s.ids, records_);
    dino_.restore_rows(policy, s.dino);
    clip_.restore_rows(policy, s.clip);
    colour_.restore_rows(policy, s.colour);
    commit(s.size, s.heap_used, s.alive, s.live_voxels);
  }

  /// Rewrites the heap (and the hits) with the alive instances' voxels only, in id order.
  template <policy_for<M> P>
  void compact(const P& policy) {
    buffer<std::uint32_t, M> starts(policy, size_ + 1);
    auto rec = records_.view();
    const std::size_t live =
        detail::range_offsets(policy, size_, detail::live_voxel_count{rec}, starts.view());
    const std::size_t spare = heap_.size() - heap_used_;
    buffer<voxel_key, M> fresh(policy, live + spare);
    buffer<std::uint16_t, M> fresh_hits(policy, live + spare);  // both before the first write
    auto fv = fresh.view();
    auto fh = fresh_hits.view();
    auto hv = heap_.view();
    auto hh = hits_.view();
    auto st = starts.view();
    detail::for_each_range_element(policy, st, live, detail::copy_live_voxel{rec, hv, hh, fv, fh});
    fill(policy, fh.subview(live, spare), std::uint16_t{1});
    for_each_index(policy, size_, detail::move_live_range{rec, st});
    heap_ = std::move(fresh);
    hits_ = std::move(fresh_hits);
    heap_used_ = live;
    live_voxels_ = live;
  }

 private:
  void check_id(std::uint32_t id, const char* where) const {
    require(id < size_, where,
            "instance " + std::to_string(id) + " does not exist (" + std::to_string(size_)
                + " instances)");
  }
  template <class P, class T>
  std::vector<std::remove_const_t<T>> range_of(const P& policy, std::uint32_t id,
                                               view<T> all) const {
    const instance_record r = record(policy, id);
    if (!r.alive || r.voxel_count == 0) return {};
    return to_host(policy, all.subview(r.voxel_begin, r.voxel_count));
  }
  template <class P, class T>
  static void grow(const P& policy, buffer<T, M>& b, std::size_t n, std::size_t used) {
    if (n <= b.size()) return;
    std::size_t cap = b.size() < 16 ? 16 : b.size();
    while (cap < n)
      cap *= 2;
    b.resize(policy, cap, used);  // the slack past `used` is uninitialised: not copied
  }

  buffer<instance_record, M> records_;
  buffer<voxel_key, M> heap_;
  buffer<std::uint16_t, M> hits_;  ///< parallel to heap_, same capacity
  feature_bank<M> dino_, clip_, colour_;
  float voxel_size_ = 0;
  std::size_t size_ = 0, alive_ = 0, heap_used_ = 0, live_voxels_ = 0;
};

}  // namespace disc

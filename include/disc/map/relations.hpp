// disc::relation_layer: the adjacency edges of a map kept current as instances change, at a cost
// that follows the change rather than the map.
//
// The mapper marks every instance a frame creates, grows or merges away. A refresh recounts only
// the edges of the marked instances: their voxels and dilations, against the voxels of the
// instances near them (found by the broad phase, clipped to the marked instance's box grown by
// one voxel, the reach of a contact). Edges between unmarked instances cannot have changed and are
// kept; edges of instances that died are dropped. The result equals disc::adjacency of the map.
#pragma once

#include <disc/core.hpp>
#include <disc/map/adjacency.hpp>
#include <disc/map/detail/box_index.hpp>
#include <disc/map/detail/region.hpp>
#include <disc/map/instance_map.hpp>

#include <cstdint>

namespace disc {

template <memory_space M>
class relation_layer {
 public:
  relation_layer() = default;
  template <policy_for<M> P>
  explicit relation_layer(const P& policy)
      : edges_{buffer<std::uint32_t, M>(policy, 0), buffer<std::uint32_t, M>(policy, 0),
               buffer<std::uint32_t, M>(policy, 0), buffer<std::uint32_t, M>(policy, 0), 0},
        marks_(policy, 0) {}

  /// The edges as of the last refresh, ascending by (first, second).
  [[nodiscard]] const instance_adjacency<M>& edges() const noexcept { return edges_; }
  /// Whether a refresh has work to do.
  [[nodiscard]] bool stale() const noexcept { return everything_ || marked_ > 0; }

  /// Makes room for marks of ids below `instances`, so that mark allocates nothing.
  template <policy_for<M> P>
  void reserve(const P& policy, std::size_t instances) {
    if (marks_.size() < instances) {
      std::size_t cap = marks_.size() < 64 ? 64 : marks_.size();
      while (cap < instances)
        cap *= 2;
      buffer<std::uint32_t, M> grown(policy, cap);
      fill(policy, grown, 0u);
      copy(policy, marks_.view(), grown.view().first(marks_.size()));
      marks_ = std::move(grown);
    }
  }
  /// Marks `ids` (ids below `instances`, the map's size) as changed: O(ids), amortised.
  template <policy_for<M> P>
  void mark(const P& policy, view<const std::uint32_t> ids, std::size_t instances) {
    if (ids.empty()) return;
    reserve(policy, instances);
    auto mv = marks_.view();
    for_each_index(policy, ids.size(), [=] DISC_HD(std::size_t i) { mv[ids[i]] = 1u; });
    marked_ += ids.size();
  }
  /// Marks the whole map: the next refresh recounts every edge (after a load or reset).
  void mark_all() noexcept { everything_ = true; }

  /// Recounts the edges of the marked instances of `map`; `index` is the map's broad phase.
  template <policy_for<M> P>
  void refresh(const P& policy, const instance_map<M>& map, const detail::box_index<M>& index);

 private:
  instance_adjacency<M> edges_;
  buffer<std::uint32_t, M> marks_;  ///< 1 for a marked id
  std::size_t marked_ = 0;
  bool everything_ = true;
};

namespace detail {

/// The marked ids (sorted), clearing their marks.
template <class P, class M>
buffer<std::uint32_t, M> take_marks(const P& policy, buffer<std::uint32_t, M>& marks,
                                    std::size_t instances) {
  auto mv = marks.view();
  buffer<std::uint32_t, M> ids(policy, instances);
  ids.resize(policy, select_indices(policy, instances, ids,
                                    [=] DISC_HD(std::uint32_t i) { return mv[i] != 0; }));
  fill(policy, marks, 0u);
  return ids;
}

/// The edges of `old` with neither end in `changed` and both alive, followed by `fresh` (whose
/// edges all have an end in `changed`), sorted by (first, second).
template <class P, class M>
instance_adjacency<M> splice_edges(const P& policy, const instance_adjacency<M>& old,
                                   const instance_adjacency<M>& fresh,
                                   view<const std::uint32_t> changed,
                                   view<const instance_record> rec) {
  auto of = old.first.view();
  auto os = old.second.view();
  buffer<std::uint32_t, M> keep(policy, old.size);
  const std::size_t k = select_indices(policy, old.size, keep, [=] DISC_HD(std::uint32_t e) {
    return rec[of[e]].alive && rec[os[e]].alive && sorted_find(changed, of[e]) == changed.size()
           && sorted_find(changed, os[e]) == changed.size();
  });
  const std::size_t n = k + fresh.size;
  buffer<std::uint64_t, M> codes(policy, n), rows(policy, n);
  auto cv = codes.view();
  auto rv = rows.view();
  auto kv = keep.view();
  auto ff = fresh.first.view();
  auto fs = fresh.second.view();
  for_each_index(policy, n, [=] DISC_HD(std::size_t i) {
    const bool kept = i < k;
    const std::uint32_t f = kept ? of[kv[i]] : ff[i - k], s = kept ? os[kv[i]] : fs[i - k];
    cv[i] = std::uint64_t{f} << 32 | s;
    rv[i] = kept ? kv[i] : (std::uint64_t{1} << 63) | (i - k);  // where its counts are
  });
  sort_by_key(policy, codes, rows);
  instance_adjacency<M> out{
      buffer<std::uint32_t, M>(policy, n), buffer<std::uint32_t, M>(policy, n),
      buffer<std::uint32_t, M>(policy, n), buffer<std::uint32_t, M>(policy, n), n};
  auto f = out.first.view();
  auto s = out.second.view();
  auto sh = out.shared.view();
  auto co = out.contacts.view();
  auto osh = old.shared.view();
  auto oco = old.contacts.view();
  auto fsh = fresh.shared.view();
  auto fco = fresh.contacts.view();
  for_each_index(policy, n, [=] DISC_HD(std::size_t i) {
    f[i] = static_cast<std::uint32_t>(cv[i] >> 32);
    s[i] = static_cast<std::uint32_t>(cv[i] & 0xffffffffu);
    const bool from_fresh = (rv[i] >> 63) != 0;
    const auto at = static_cast<std::size_t>(rv[i] & ~(std::uint64_t{1} << 63));
    sh[i] = from_fresh ? fsh[at] : osh[at];
    co[i] = from_fresh ? fco[at] : oco[at];
  });
  return out;
}

/// The edges of the alive `changed` instances, against every instance near them.
template <class P, class M>
instance_adjacency<M> edges_of(const P& policy, const instance_map<M>& map,
                               const box_index<M>& index, view<const std::uint32_t> changed) {
  auto rec = map.records();
  buffer<std::uint32_t, M> alive(policy, changed.size());
  alive.resize(policy, copy_if(policy, changed, alive,
                               [=] DISC_HD(std::uint32_t id) { return rec[id].alive != 0; }));
  const float s = map.voxel_size();
  buffer<aabb<float>, M> reach(policy, alive.size());
  auto av = alive.view();
  auto bv = reach.view();
  for_each_index(policy, alive.size(), [=] DISC_HD(std::size_t i) {
    bv[i] = inflate(rec[av[i]].box, s);  // still a union of whole voxel cubes
  });
  const auto pairs = index.candidate_pairs(policy, rec, reach.view(), 0.0f);
  const region_pairs rp{pairs.view(), reach.view(), rec, map.heap(), s};
  const std::size_t own = transform_reduce(
      policy, alive.size(),
      [=] DISC_HD(std::size_t i) -> std::size_t {
        return rec[av[i]].voxel_count * std::size_t{28};
      },
      std::size_t{0}, plus{});
  buffer<std::uint64_t, M> keys;
  buffer<std::uint32_t, M> tags;
  region_voxels(policy, rp, own, 0, keys, tags);
  dilated_entries(policy, rec, map.heap(), av, keys, tags, 0);
  sort_entries(policy, keys, tags);
  return count_edges(policy, keys, tags, edge_scope{av, false});
}

}  // namespace detail

template <memory_space M>
template <policy_for<M> P>
void relation_layer<M>::refresh(const P& policy, const instance_map<M>& map,
                                const detail::box_index<M>& index) {
  if (everything_) {
    edges_ = adjacency(policy, map);
    if (marks_.size() > 0) fill(policy, marks_, 0u);
    everything_ = false;
    marked_ = 0;
    return;
  }
  if (marked_ == 0) return;
  const std::size_t n = map.size() < marks_.size() ? map.size() : marks_.size();
  const auto changed = detail::take_marks(policy, marks_, n);
  marked_ = 0;
  const auto fresh = detail::edges_of(policy, map, index, changed.view());
  edges_ = detail::splice_edges(policy, edges_, fresh, changed.view(), map.records());
}

}  // namespace disc

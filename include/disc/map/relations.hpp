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
#include <disc/core/functional.hpp>
#include <disc/map/adjacency.hpp>
#include <disc/map/detail/box_index.hpp>
#include <disc/map/detail/region.hpp>
#include <disc/map/instance_map.hpp>

#include <cstdint>

namespace disc {

namespace detail {
/// Marks instance ids[i] (marks[id] = 1): relation_layer::mark.
struct set_mark {
  view<std::uint32_t> marks;
  view<const std::uint32_t> ids;
  DISC_HD void operator()(std::size_t i) const { marks[ids[i]] = 1u; }
};
}  // namespace detail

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
    for_each_index(policy, ids.size(), detail::set_mark{marks_.view(), ids});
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
  ids.resize(policy, select_indices(policy, instances, ids, is_nonzero_at<std::uint32_t>{mv}));
  fill(policy, marks, 0u);
  return ids;
}

/// Whether edge e (first[e], second[e]) has both ends alive and neither in `changed`.
struct is_unchanged_edge {
  view<const instance_record> rec;
  view<const std::uint32_t> first;
  view<const std::uint32_t> second;
  view<const std::uint32_t> changed;
  DISC_HD bool operator()(std::uint32_t e) const {
    return rec[first[e]].alive && rec[second[e]].alive
           && sorted_find(changed, first[e]) == changed.size()
           && sorted_find(changed, second[e]) == changed.size();
  }
};

/// Spliced edge i, kept edge keep[i] of the old ones for i < k, else fresh edge i - k: its code
/// (first << 32 | second) and where its counts are (bit 63 set: in the fresh edges).
struct spliced_edge_code {
  std::size_t k;
  view<const std::uint32_t> old_first;
  view<const std::uint32_t> old_second;
  view<std::uint32_t> keep;
  view<const std::uint32_t> fresh_first;
  view<const std::uint32_t> fresh_second;
  view<std::uint64_t> codes;
  view<std::uint64_t> rows;
  DISC_HD void operator()(std::size_t i) const {
    const bool kept = i < k;
    const std::uint32_t f = kept ? old_first[keep[i]] : fresh_first[i - k],
                        s = kept ? old_second[keep[i]] : fresh_second[i - k];
    codes[i] = std::uint64_t{f} << 32 | s;
    rows[i] = kept ? keep[i] : (std::uint64_t{1} << 63) | (i - k);  // where its counts are
  }
};

/// Edge i of the splice from sorted codes[i] and rows[i] (spliced_edge_code): its ends and the
/// counts of the old or fresh edge it came from.
struct write_spliced_edge {
  view<std::uint64_t> codes;
  view<std::uint64_t> rows;
  view<std::uint32_t> first;
  view<std::uint32_t> second;
  view<std::uint32_t> shared;
  view<std::uint32_t> contacts;
  view<const std::uint32_t> old_shared;
  view<const std::uint32_t> old_contacts;
  view<const std::uint32_t> fresh_shared;
  view<const std::uint32_t> fresh_contacts;
  DISC_HD void operator()(std::size_t i) const {
    first[i] = static_cast<std::uint32_t>(codes[i] >> 32);
    second[i] = static_cast<std::uint32_t>(codes[i] & 0xffffffffu);
    const bool from_fresh = (rows[i] >> 63) != 0;
    const auto at = static_cast<std::size_t>(rows[i] & ~(std::uint64_t{1} << 63));
    shared[i] = from_fresh ? fresh_shared[at] : old_shared[at];
    contacts[i] = from_fresh ? fresh_contacts[at] : old_contacts[at];
  }
};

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
  const std::size_t k =
      select_indices(policy, old.size, keep, is_unchanged_edge{rec, of, os, changed});
  const std::size_t n = k + fresh.size;
  buffer<std::uint64_t, M> codes(policy, n), rows(policy, n);
  auto cv = codes.view();
  auto rv = rows.view();
  for_each_index(
      policy, n,
      spliced_edge_code{k, of, os, keep.view(), fresh.first.view(), fresh.second.view(), cv, rv});
  sort_by_key(policy, codes, rows);
  instance_adjacency<M> out{
      buffer<std::uint32_t, M>(policy, n), buffer<std::uint32_t, M>(policy, n),
      buffer<std::uint32_t, M>(policy, n), buffer<std::uint32_t, M>(policy, n), n};
  for_each_index(policy, n,
                 write_spliced_edge{cv, rv, out.first.view(), out.second.view(), out.shared.view(),
                                    out.contacts.view(), old.shared.view(), old.contacts.view(),
                                    fresh.shared.view(), fresh.contacts.view()});
  return out;
}

/// reach[i] = the box of instance ids[i] grown by one voxel (`size`), the reach of a contact.
struct contact_reach {
  view<const instance_record> rec;
  view<std::uint32_t> ids;
  float size;
  view<aabb<float>> reach;
  DISC_HD void operator()(std::size_t i) const {
    reach[i] = inflate(rec[ids[i]].box, size);  // still a union of whole voxel cubes
  }
};

/// The edges of the alive `changed` instances, against every instance near them.
template <class P, class M>
instance_adjacency<M> edges_of(const P& policy, const instance_map<M>& map,
                               const box_index<M>& index, view<const std::uint32_t> changed) {
  auto rec = map.records();
  buffer<std::uint32_t, M> alive(policy, changed.size());
  alive.resize(policy, copy_if(policy, changed, alive, is_alive{rec}));
  const float s = map.voxel_size();
  buffer<aabb<float>, M> reach(policy, alive.size());
  auto av = alive.view();
  for_each_index(policy, alive.size(), contact_reach{rec, av, s, reach.view()});
  const auto pairs = index.candidates(policy, rec, reach.view(), 0.0f).pairs;
  const region_pairs rp{pairs.view(), reach.view(), rec, map.heap(), s};
  const std::size_t own =
      transform_reduce(policy, alive.size(), dilated_entry_count{rec, av}, std::size_t{0}, plus{});
  buffer<std::uint64_t, M> keys;
  buffer<std::uint32_t, M> tags;
  region_voxels(policy, rp, region_coder{}, own, 0, keys, tags);  // by key: compared with keys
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

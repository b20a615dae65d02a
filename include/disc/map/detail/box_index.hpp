// The broad phase over instance boxes, with a per-frame cost bounded by the frame: the
// logarithmic method (Bentley and Saxe) over LBVHs. Changed instances join a short pending list
// that queries test box by box; when it outgrows `base` ids it is merged, with the instances'
// current boxes, into the first level that can hold it (level k holds at most base * fan^(k+1)
// ids), emptying the levels below, which it absorbs. An id is rebuilt at most fan times per level
// and there are O(log N) levels, so a change costs O(fan log N) amortised, and a query visits
// the pending list and one tree per level. An entry goes stale when its instance changes again
// (a newer entry, or the pending list, holds the new box) or dies; every hit is checked against
// the instance's current box and alive flag, and merges drop stale entries, so results are
// exact.
#pragma once

#include <disc/core.hpp>
#include <disc/core/detail/runs.hpp>
#include <disc/core/detail/sort_bits.hpp>
#include <disc/map/instance_map.hpp>
#include <disc/spatial/lbvh.hpp>

#include <atomic>
#include <cstdint>
#include <vector>

namespace disc::detail {

inline constexpr int max_box_levels = 24;

/// Whether a record belongs in a tree: alive, with a box (an empty box meets no query, and the
/// instance is updated again once it has voxels).
DISC_HD inline bool indexable(const instance_record& r) {
  return r.alive != 0 && is_valid(r.box);
}

/// Whether instance id's record is indexable.
struct is_indexable {
  view<const instance_record> rec;
  DISC_HD bool operator()(std::uint32_t id) const { return indexable(rec[id]); }
};

/// The kernel-side view of a box_index: the trees and their leaf ids, then the pending list.
struct box_levels_ref {
  lbvh_ref<float> tree[max_box_levels] = {};
  const std::uint32_t* ids[max_box_levels] = {};
  const std::uint32_t* pending = nullptr;
  std::uint32_t pending_size = 0;
  std::uint32_t levels = 0;
  std::uint32_t part_bits = 0;  ///< each structure is searched in 2^part_bits parts
  view<const instance_record> rec;
  view<const aabb<float>> queries;
  float margin = 0;

  /// Work items: part p of structure l for query q, as (q * (levels + 1) + l) * 2^part_bits + p;
  /// l == levels is the pending list. A floor's box meets hundreds of instances: split into
  /// parts, its search no longer holds up a warp of short ones.
  DISC_HD std::size_t items() const noexcept {
    return (queries.size() * (levels + 1)) << part_bits;
  }
  DISC_HD std::size_t query_of(std::size_t item) const noexcept {
    return (item >> part_bits) / (levels + 1);
  }

  /// Calls emit(id) for every alive instance whose current box, grown by margin, meets the
  /// query of `item`, as found in the part of the structure of `item` (an id may come from
  /// several structures, and from one part of each).
  template <class Emit>
  DISC_HD void visit(std::size_t item, Emit&& emit) const {
    const aabb<float> query = queries[query_of(item)];
    const auto l = static_cast<std::uint32_t>((item >> part_bits) % (levels + 1));
    const auto part = static_cast<std::uint32_t>(item & ((std::size_t{1} << part_bits) - 1));
    const auto hit = [&](std::uint32_t id) {
      if (rec[id].alive && intersects(inflate(rec[id].box, margin), query)) emit(id);
    };
    if (l == levels) {
      for (std::uint32_t i = part; i < pending_size; i += std::uint32_t{1} << part_bits)
        hit(pending[i]);
      return;
    }
    // inflate is monotone, so a node whose grown box misses the query holds no grown leaf that
    // meets it: the same test as the exact one, no rounding gap.
    const std::uint32_t* leaf_ids = ids[l];
    tree[l].traverse_part(
        part, part_bits,
        [&](const aabb<float>& b) { return intersects(inflate(b, margin), query); },
        [&](std::uint32_t leaf) { hit(leaf_ids[leaf]); });
  }
};

/// The sorted, unique ids of a and b whose records are indexable.
template <class P, class M = memory_space_t<P>>
buffer<std::uint32_t, M> indexable_union(const P& policy, view<const instance_record> rec,
                                         buffer<std::uint32_t, M> a, view<const std::uint32_t> b) {
  buffer<std::uint32_t, M> all(policy, a.size() + b.size());
  for_each_indices(policy, copy_loop(a.view(), all.view().first(a.size())),
                   copy_loop(b, all.view().subview(a.size(), b.size())));
  sort_bits(policy, all, key_bits_for(rec.size()));
  all = unique_sorted(policy, all);
  buffer<std::uint32_t, M> out(policy, all.size());
  const std::size_t n = copy_if(policy, all, out, is_indexable{rec});
  out.resize(policy, n);
  return out;
}

/// boxes[i] = the current box of instance ids[i].
struct box_of_id {
  view<aabb<float>> boxes;
  view<const instance_record> rec;
  view<const std::uint32_t> ids;
  DISC_HD void operator()(std::size_t i) const { boxes[i] = rec[ids[i]].box; }
};

/// The current boxes of `ids`.
template <class P, class M = memory_space_t<P>>
buffer<aabb<float>, M> boxes_of(const P& policy, view<const instance_record> rec,
                                view<const std::uint32_t> ids) {
  buffer<aabb<float>, M> boxes(policy, ids.size());
  for_each_index(policy, ids.size(), box_of_id{boxes.view(), rec, ids});
  return boxes;
}

/// Appends the hits of work item t as id << 32 | query at hits[cursor[0]++] while they fit; the
/// cursor counts them all. Their order varies from run to run; the caller sorts them.
struct append_candidates {
  box_levels_ref r;
  view<std::uint32_t> cursor;
  view<std::uint64_t> hits;
  DISC_HD void operator()(std::size_t t) const {
    const std::uint64_t q = r.query_of(t);
    r.visit(t, [&](std::uint32_t id) {
      const std::uint32_t at = atomic_fetch_add(cursor[0], 1u);
      if (at < hits.size()) hits[at] = std::uint64_t{id} << 32 | q;
    });
  }
};

/// Hits sorted by (instance, query): the group is the instance, the item the pair.
struct hit_order {
  view<const std::uint64_t> hits;
  DISC_HD bool same_group(std::size_t i, std::size_t j) const {
    return hits[i] >> 32 == hits[j] >> 32;
  }
  DISC_HD bool same_item(std::size_t i, std::size_t j) const { return hits[i] == hits[j]; }
};

/// Writes sorted hit i, where it is the first of its pair or instance, to the slot the scanned
/// counts give it.
struct scatter_firsts {
  view<const std::uint64_t> hits;
  view<const first_counts> at;
  view<std::uint64_t> pairs;
  view<std::uint32_t> instances;
  DISC_HD void operator()(std::size_t i) const {
    const first_counts a = at[i], b = at[i + 1];
    if (b.items != a.items) pairs[a.items] = hits[i];
    if (b.groups != a.groups) instances[a.groups] = static_cast<std::uint32_t>(hits[i] >> 32);
  }
};

/// The broad phase's answer for a set of query boxes.
template <memory_space M>
struct candidate_set {
  buffer<std::uint64_t, M> pairs;      ///< (instance, query) as id << 32 | query, ascending, unique
  buffer<std::uint32_t, M> instances;  ///< the distinct instances of pairs, ascending
};

template <memory_space M>
class box_index {
 public:
  static constexpr std::size_t base = 1024, fan = 4;

  box_index() = default;
  template <policy_for<M> P>
  explicit box_index(const P& policy) : pending_(policy, 0) {}

  /// The (instance, query) pairs of every alive instance whose current box, grown by margin,
  /// meets a query box, and those instances. Two waits for the device: the hits' count and the
  /// distinct counts (deduplication and the instances share one scan); three when the hits
  /// outgrow twice the last call's.
  template <policy_for<M> P>
  candidate_set<M> candidates(const P& policy, view<const instance_record> rec,
                              view<const aabb<float>> queries, float margin) const {
    const buffer<std::uint64_t, M> hits = sorted_hits(policy, rec, queries, margin);
    const std::size_t n = hits.size();
    buffer<first_counts, M> at(policy, n + 1);
    count_firsts(policy, hit_order{hits.view()}, n, at.view());
    const auto [total] = read_each(policy, at.view().subview(n, 1));
    candidate_set<M> out{buffer<std::uint64_t, M>(policy, total.items),
                         buffer<std::uint32_t, M>(policy, total.groups)};
    for_each_index(policy, n,
                   scatter_firsts{hits.view(), at.view(), out.pairs.view(), out.instances.view()});
    return out;
  }

  /// Records that `ids` changed (or were created): they join the pending list, which is merged
  /// into the trees once it outgrows `base`. The list keeps repeats (an instance seen in many
  /// frames) until it outgrows `base`, and only then drops them (a sort and a wait for the
  /// device), so most updates wait for nothing; queries count a repeated hit once. Strong
  /// exception safety: on a failed allocation the index is as it was.
  template <policy_for<M> P>
  void update(const P& policy, view<const instance_record> rec, view<const std::uint32_t> ids) {
    if (ids.empty()) return;
    buffer<std::uint32_t, M> next(policy, pending_.size() + ids.size());
    for_each_indices(policy, copy_loop(pending_.view(), next.view().first(pending_.size())),
                     copy_loop(ids, next.view().subview(pending_.size(), ids.size())));
    if (next.size() > base) {
      sort_bits(policy, next, key_bits_for(rec.size()));
      next = unique_sorted(policy, next);
    }
    if (next.size() > base)
      cascade(policy, rec, std::move(next));
    else
      pending_ = std::move(next);
  }

  /// Rebuilds from scratch over the alive instances of `rec`, in the first level that holds them
  /// (strong exception safety, as update).
  template <policy_for<M> P>
  void rebuild(const P& policy, view<const instance_record> rec) {
    buffer<std::uint32_t, M> all(policy, rec.size());
    all.resize(policy, select_indices(policy, rec.size(), all, is_indexable{rec}));
    std::vector<level> levels;
    levels.reserve(max_box_levels);
    if (all.size() > base) {
      std::size_t k = 0;
      while (capacity(k) < all.size())
        ++k;
      levels.resize(k + 1);
      build_level(policy, rec, levels[k], std::move(all));
      all = buffer<std::uint32_t, M>(policy, 0);
    }
    levels_ = std::move(levels);
    pending_ = std::move(all);
  }

  /// Ids held per level (stale entries included), then the pending list's size.
  [[nodiscard]] std::vector<std::size_t> sizes() const {
    std::vector<std::size_t> s;
    for (const auto& l : levels_)
      s.push_back(l.ids.size());
    s.push_back(pending_.size());
    return s;
  }
  static constexpr std::size_t capacity(std::size_t level) noexcept {
    std::size_t c = base * fan;
    for (std::size_t k = 0; k < level; ++k)
      c *= fan;
    return c;
  }

 private:
  /// Every (instance, query) hit of the levels, sorted; an instance in two levels hits twice.
  /// One search appends the hits into room for twice the last call's (a search that counted
  /// them first, then wrote them, kept the frame's front end waiting for both): a second one
  /// runs only when they did not fit.
  template <policy_for<M> P>
  buffer<std::uint64_t, M> sorted_hits(const P& policy, view<const instance_record> rec,
                                       view<const aabb<float>> queries, float margin) const {
    box_levels_ref r = ref(rec, queries, margin);
    // Parts pay off where threads are many and a warp waits for its longest search.
    r.part_bits = is_cuda_policy_v<P> ? 5 : 0;
    buffer<std::uint32_t, M> cursor(policy, 1);
    buffer<std::uint64_t, M> hits(policy, hit_room_.get());
    const auto search = [&] {
      fill(policy, cursor, 0u);
      for_each_index(policy, r.items(), append_candidates{r, cursor.view(), hits.view()});
      return std::size_t{std::get<0>(read_each(policy, cursor.view()))};
    };
    std::size_t total = search();
    if (total > hits.size()) {
      hits = buffer<std::uint64_t, M>(policy, total);
      total = search();
    }
    hits.resize(policy, total);
    hit_room_.set(2 * total);
    sort_bits(policy, hits, 32 + key_bits_for(rec.size()));  // ids below rec.size()
    return hits;
  }

  /// The room sorted_hits gives its hits; only a sizing guess, so relaxed.
  class size_hint {
   public:
    size_hint() = default;
    size_hint(const size_hint& o) noexcept : n_(o.get()) {}
    size_hint& operator=(const size_hint& o) noexcept {
      set(o.get());
      return *this;
    }
    [[nodiscard]] std::size_t get() const noexcept { return n_.load(std::memory_order_relaxed); }
    void set(std::size_t n) const noexcept { n_.store(n, std::memory_order_relaxed); }

   private:
    mutable std::atomic<std::size_t> n_{0};
  };

  struct level {
    lbvh<float, M> tree;
    buffer<std::uint32_t, M> ids;  ///< leaf i of the tree is instance ids[i]
  };

  [[nodiscard]] box_levels_ref ref(view<const instance_record> rec, view<const aabb<float>> queries,
                                   float margin) const {
    box_levels_ref r;
    for (std::size_t k = 0; k < levels_.size(); ++k) {
      r.tree[k] = levels_[k].tree.ref();
      r.ids[k] = levels_[k].ids.data();
    }
    r.levels = static_cast<std::uint32_t>(levels_.size());
    r.pending = pending_.data();
    r.pending_size = static_cast<std::uint32_t>(pending_.size());
    r.rec = rec;
    r.queries = queries;
    r.margin = margin;
    return r;
  }

  /// Moves `carry` (the pending list) up: through every level it overflows together with, into
  /// the first one that holds the union. Builds first, then commits with moves only.
  template <class P>
  void cascade(const P& policy, view<const instance_record> rec, buffer<std::uint32_t, M> carry) {
    std::size_t k = 0;
    for (;; ++k) {
      require(k < std::size_t(max_box_levels), "disc::mapper", "broad phase: too many levels");
      const view<const std::uint32_t> held =
          k < levels_.size() ? levels_[k].ids.view() : view<const std::uint32_t>{};
      carry = indexable_union(policy, rec, std::move(carry), held);
      if (carry.size() <= capacity(k)) break;
    }
    level built;
    build_level(policy, rec, built, std::move(carry));
    buffer<std::uint32_t, M> empty(policy, 0);
    levels_.reserve(max_box_levels);  // no reallocation below: emplace_back cannot fail
    if (k == levels_.size()) levels_.emplace_back();
    for (std::size_t i = 0; i < k; ++i)
      levels_[i] = level{};
    levels_[k] = std::move(built);
    pending_ = std::move(empty);
  }

  template <class P>
  static void build_level(const P& policy, view<const instance_record> rec, level& l,
                          buffer<std::uint32_t, M> ids) {
    l.tree.build(policy, boxes_of(policy, rec, ids.view()));
    l.ids = std::move(ids);
  }

  std::vector<level> levels_;
  size_hint hit_room_;
  buffer<std::uint32_t, M> pending_;
};

}  // namespace disc::detail

// The broad phase over instance boxes: an LBVH over the boxes as they were at its last build,
// plus the list of instances changed since, tested one by one against every query box. The tree
// is rebuilt when that list passes max(256, tree / 4), so rebuilds cost O(1) amortised per
// change; the price is that a frame tests up to tree / 4 changed boxes per segment, a pass that
// grows with the map in the worst case (cheap box tests, but not bounded by the frame). An
// incrementally updated tree would remove it.
#pragma once

#include <disc/core.hpp>
#include <disc/map/instance_map.hpp>
#include <disc/spatial/lbvh.hpp>

#include <cstdint>

namespace disc::detail {

template <memory_space M>
class box_index {
 public:
  box_index() = default;
  template <policy_for<M> P>
  explicit box_index(const P& policy) : tree_ids_(policy, 0), dirty_(policy, 0) {}

  /// Alive instances whose current box, grown by margin, meets one of the query boxes; sorted,
  /// unique.
  template <policy_for<M> P>
  buffer<std::uint32_t, M> candidates(const P& policy, view<const instance_record> rec,
                                      view<const aabb<float>> queries, float margin) const {
    buffer<std::uint32_t, M> hits(policy, 0);
    std::size_t n_tree = 0;
    if (tree_size_ > 0 && !queries.empty()) {
      const auto r = tree_.query_overlaps(policy, queries, margin);
      n_tree = r.indices.size();
      hits = buffer<std::uint32_t, M>(policy, n_tree + dirty_count_ * queries.size());
      auto hv = hits.view();
      auto ti = tree_ids_.view();
      auto ri = r.indices.view();
      for_each_index(policy, n_tree, [=] DISC_HD(std::size_t i) { hv[i] = ti[ri[i]]; });
    } else {
      hits = buffer<std::uint32_t, M>(policy, dirty_count_ * queries.size());
    }
    auto hv = hits.view();
    auto dv = dirty_.view();
    const std::size_t nd = dirty_count_;
    for_each_index(policy, nd * queries.size(),
                   [=] DISC_HD(std::size_t i) { hv[n_tree + i] = dv[i % nd]; });
    // Keep the hits whose current box (not the one the tree was built with) meets the query.
    const std::size_t n = hits.size();
    buffer<std::uint32_t, M> keep(policy, n);
    const std::size_t kept =
        copy_if(policy, hits, keep, [=] DISC_HD(std::uint32_t id) { return rec[id].alive != 0; });
    keep.resize(policy, kept);
    sort(policy, keep);
    const std::size_t u = unique(policy, keep);
    keep.resize(policy, u);
    return filter_exact(policy, rec, queries, margin, std::move(keep));
  }

  /// Records that `ids` changed (or were created) since the last build.
  template <policy_for<M> P>
  void mark(const P& policy, view<const std::uint32_t> ids) {
    if (ids.empty()) return;
    buffer<std::uint32_t, M> next(policy, dirty_count_ + ids.size());
    copy(policy, dirty_.view().first(dirty_count_), next.view().first(dirty_count_));
    copy(policy, ids, next.view().subview(dirty_count_, ids.size()));
    sort(policy, next);
    dirty_count_ = unique(policy, next);
    dirty_ = std::move(next);
  }

  /// Rebuilds the tree over the alive instances when the changed list has outgrown it.
  template <policy_for<M> P>
  void maybe_rebuild(const P& policy, const instance_map<M>& map) {
    if (dirty_count_ <= rebuild_floor && dirty_count_ * 4 <= tree_size_) return;
    rebuild(policy, map);
  }
  template <policy_for<M> P>
  void rebuild(const P& policy, const instance_map<M>& map) {
    tree_ids_ = map.alive_ids(policy);
    buffer<aabb<float>, M> boxes(policy, tree_ids_.size());
    auto rec = map.records();
    auto ids = tree_ids_.view();
    auto bv = boxes.view();
    for_each_index(policy, ids.size(), [=] DISC_HD(std::size_t i) { bv[i] = rec[ids[i]].box; });
    tree_.build(policy, boxes);
    tree_size_ = ids.size();
    dirty_count_ = 0;
  }

  [[nodiscard]] std::size_t tree_size() const noexcept { return tree_size_; }
  [[nodiscard]] std::size_t dirty_size() const noexcept { return dirty_count_; }
  static constexpr std::size_t rebuild_floor = 256;

  /// The ids whose current box, grown by margin, meets a query box (public for nvcc's lambdas).
  template <class P>
  static buffer<std::uint32_t, M> filter_exact(const P& policy, view<const instance_record> rec,
                                               view<const aabb<float>> queries, float margin,
                                               buffer<std::uint32_t, M> ids) {
    buffer<std::uint32_t, M> out(policy, ids.size());
    const std::size_t n = copy_if(policy, ids, out, [=] DISC_HD(std::uint32_t id) {
      const aabb<float> b = inflate(rec[id].box, margin);
      for (std::size_t q = 0; q < queries.size(); ++q)
        if (intersects(b, queries[q])) return true;
      return false;
    });
    out.resize(policy, n);
    return out;
  }

 private:
  lbvh<float, M> tree_;
  buffer<std::uint32_t, M> tree_ids_;
  buffer<std::uint32_t, M> dirty_;
  std::size_t tree_size_ = 0, dirty_count_ = 0;
};

}  // namespace disc::detail

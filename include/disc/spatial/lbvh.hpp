// disc::lbvh: a linear bounding volume hierarchy over axis-aligned boxes, built and queried in
// bulk on either backend; the broad phase that finds which map instances may overlap.
//
// Build (Karras 2012, Apetrei 2014, as in ArborX): 63-bit Morton codes of the box centres over the
// centres' bounds, a stable radix sort (disc::sort_by_key, so equal codes stay in index order and
// Karras' index tie-break holds), then one bottom-up pass that builds the radix tree and fits the
// boxes with atomics, and one pass that threads the ropes of the stackless traversal.
// Queries run one thread per query through for_each_index; list results use a count pass, an
// exclusive scan and a fill pass (CSR, no per-query limit), sorted per query so that they are
// deterministic and identical on both backends.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/copy.hpp>
#include <disc/core/functional.hpp>
#include <disc/core/numeric.hpp>
#include <disc/core/sort.hpp>
#include <disc/spatial/aabb.hpp>
#include <disc/spatial/detail/lbvh_build.hpp>
#include <disc/spatial/detail/lbvh_query.hpp>
#include <disc/spatial/detail/traversal.hpp>

#include <cstddef>
#include <cstdint>
#include <string>
#include <type_traits>
#include <utility>

namespace disc {

/// Overlap query result in CSR form, in memory space M: the hits of query q are
/// `indices[offsets[q], offsets[q + 1])`, ascending; `offsets` has queries + 1 entries.
template <memory_space M>
struct overlap_result {
  buffer<std::size_t, M> offsets;
  buffer<std::uint32_t, M> indices;
  /// The number of queries.
  [[nodiscard]] std::size_t queries() const noexcept {
    return offsets.empty() ? 0 : offsets.size() - 1;
  }
};

/// k-nearest result in memory space M: query q's neighbours are `indices[q * k, (q + 1) * k)`
/// with squared box distances `distances[...]`, ascending by (distance, index). `k` is the
/// requested k capped at the tree's size.
template <class T, memory_space M>
struct nearest_result {
  std::size_t k = 0;
  buffer<std::uint32_t, M> indices;
  buffer<T, M> distances;
};

/// A bounding volume hierarchy over `n < 2^31` boxes of type `aabb<T>` (T float or double), kept
/// in memory space M. The tree stores indices into the caller's box array: every query reports
/// box i as the index i, so the caller keeps its own per-box data. Move-only; built and queried
/// with a policy whose memory space is M. Capacity is kept across builds: rebuilding with at most
/// as many boxes allocates nothing.
template <class T, memory_space M>
class lbvh {
  static_assert(std::is_floating_point_v<T>, "disc::lbvh holds float or double boxes");

 public:
  using value_type = T;
  using memory_space = M;

  /// An empty tree.
  lbvh() = default;

  /// Builds the tree of `boxes` (a view, buffer or vector the policy can read). See build().
  template <policy_for<M> P, viewable Boxes>
  lbvh(const P& policy, Boxes&& boxes) {
    build(policy, std::forward<Boxes>(boxes));
  }

  /// (Re)builds the tree over `boxes`. Throws `disc::error` ("disc::lbvh::build: box 7 ...")
  /// when a box is not valid (a coordinate NaN or infinite, or min > max on an axis), naming the
  /// first such index, or when there are 2^31 boxes or more; the tree is then unchanged. Flat and
  /// point-like boxes, duplicates and 0 or 1 boxes are fine. Blocks until the input is checked.
  template <policy_for<M> P, viewable Boxes>
  void build(const P& policy, Boxes&& boxes_arg) {
    constexpr const char* where = "disc::lbvh::build";
    auto boxes = as_view(boxes_arg);
    static_assert(std::is_same_v<std::remove_const_t<element_t<Boxes>>, aabb<T>>,
                  "disc::lbvh::build takes boxes of the tree's aabb<T>");
    require(boxes.size() < (std::size_t{1} << 31), where, "at most 2^31 - 1 boxes");
    const auto n = static_cast<std::uint32_t>(boxes.size());
    const auto summary = summarise(policy, boxes, where);
    reserve(policy, n);
    size_ = 0;  // a failure below (a CUDA error) leaves an empty tree
    bounds_ = summary.bounds;
    if (n == 0) return;
    const auto lo = summary.centres.min;
    const auto hi = summary.centres.max;
    auto inv = [](T a, T b) {
      return b > a ? T(1) / (b - a) : T(0);
    };
    const vec3<T> inv_extent{inv(lo.x, hi.x), inv(lo.y, hi.y), inv(lo.z, hi.z)};
    for_each_index(policy, n,
                   detail::morton_pass<T>{boxes.data(), codes_.data(), order_.data(),
                                          scratch().arrivals, lo, inv_extent, n});
    sort_by_key(policy, codes_.view().first(n), order_.view().first(n));
    fit(policy, boxes, n);
    for_each_index(policy, 2 * std::size_t{n} - 1,
                   detail::rope_pass<T>{nodes_.data(), scratch().last, scratch().right, n});
    size_ = n;
  }

  /// Refits the boxes after they moved, keeping the tree's topology (the order of the last
  /// build): queries stay exact, though a tree far from its build positions gets slower.
  /// `boxes` holds size() boxes, index i being box i of the last build. Throws `disc::error` for
  /// a size mismatch or an invalid box (naming it); the tree is then unchanged.
  template <policy_for<M> P, viewable Boxes>
  void refit(const P& policy, Boxes&& boxes_arg) {
    constexpr const char* where = "disc::lbvh::refit";
    auto boxes = as_view(boxes_arg);
    detail::require_equal_sizes(boxes.size(), size_, where, "boxes", "the tree");
    const auto summary = summarise(policy, boxes, where);
    bounds_ = summary.bounds;
    if (size_ == 0) return;
    const auto n = static_cast<std::uint32_t>(size_);
    size_ = 0;
    if (n > 1) for_each_index(policy, n - 1, detail::clear_arrivals{scratch().arrivals});
    fit(policy, boxes, n);
    size_ = n;
  }

  /// The number of boxes.
  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  [[nodiscard]] bool empty() const noexcept { return size_ == 0; }
  /// The bounds of all boxes (`aabb<T>::empty()` for an empty tree).
  [[nodiscard]] aabb<T> bounds() const noexcept { return bounds_; }

  /// The device-callable view for fused kernels (see lbvh_ref); valid until the next build or
  /// refit, or the tree's destruction.
  [[nodiscard]] lbvh_ref<T> ref() const noexcept {
    return {nodes_.data(), root_.data(), static_cast<std::uint32_t>(size_)};
  }

  /// For every query box q, the indices of all tree boxes that intersect q grown by `margin` on
  /// every side (closed boxes: touching counts), ascending, in CSR form. Throws `disc::error`
  /// ("disc::lbvh::query_overlaps: ...") when margin is negative or not finite or a query box is
  /// not valid (naming the first). Blocks until the result size is known.
  template <policy_for<M> P, viewable Queries>
  overlap_result<M> query_overlaps(const P& policy, Queries&& queries_arg, T margin = T(0)) const {
    constexpr const char* where = "disc::lbvh::query_overlaps";
    auto queries = as_view(queries_arg);
    static_assert(std::is_same_v<std::remove_const_t<element_t<Queries>>, aabb<T>>,
                  "disc::lbvh::query_overlaps takes query boxes of the tree's aabb<T>");
    check_margin(margin, where);
    const std::size_t m = queries.size();
    check_first_invalid(policy, m, detail::invalid_box_index<T>{queries.data()}, where,
                        "query box");
    overlap_result<M> out{buffer<std::size_t, M>(policy, m + 1), {}};
    std::size_t* offsets = out.offsets.data();
    const auto order = query_order(policy, view<const aabb<T>>(queries));
    for_each_index(
        policy, m,
        detail::overlap_count_pass<T>{ref(), queries.data(), order.data(), margin, offsets});
    const std::size_t total = scan_counts(policy, out.offsets, where);
    out.indices = buffer<std::uint32_t, M>(policy, total);
    if (total != 0) {
      for_each_index(policy, m,
                     detail::overlap_fill_pass<T>{ref(), queries.data(), order.data(), margin,
                                                  offsets, out.indices.data()});
    }
    return out;
  }

  /// Every pair (i, j), i < j, of tree boxes that intersect once box i is grown by `margin`,
  /// ordered by i then j. Throws `disc::error` when margin is negative or not finite. Blocks
  /// until the number of pairs is known.
  template <policy_for<M> P>
  buffer<index_pair, M> self_overlaps(const P& policy, T margin = T(0)) const {
    constexpr const char* where = "disc::lbvh::self_overlaps";
    check_margin(margin, where);
    const std::size_t n = size_;
    buffer<std::size_t, M> offsets(policy, n + 1);
    const detail::lbvh_node<T>* leaves = nodes_.data() + (n == 0 ? 0 : n - 1);
    for_each_index(policy, n, detail::self_count_pass<T>{ref(), leaves, margin, offsets.data()});
    const std::size_t total = scan_counts(policy, offsets, where);
    buffer<index_pair, M> pairs(policy, total);
    if (total != 0) {
      for_each_index(
          policy, n,
          detail::self_fill_pass<T>{ref(), leaves, margin, offsets.data(), pairs.data()});
    }
    return pairs;
  }

  /// For every point, the min(k, size()) tree boxes nearest to it by squared box distance (0 for
  /// a box containing the point), ascending, ties broken by the smaller index. Throws
  /// `disc::error` ("disc::lbvh::query_nearest: ...") when k == 0 or a point is not finite
  /// (naming the first).
  template <policy_for<M> P, viewable Points>
  nearest_result<T, M> query_nearest(const P& policy, Points&& points_arg, std::size_t k) const {
    constexpr const char* where = "disc::lbvh::query_nearest";
    auto points = as_view(points_arg);
    static_assert(std::is_same_v<std::remove_const_t<element_t<Points>>, vec3<T>>,
                  "disc::lbvh::query_nearest takes points of the tree's vec3<T>");
    require(k != 0, where, "k must be at least 1");
    const std::size_t m = points.size();
    check_first_invalid(policy, m, detail::invalid_point_index<T>{points.data()}, where,
                        "query point");
    nearest_result<T, M> out;
    out.k = k < size_ ? k : size_;
    out.indices = buffer<std::uint32_t, M>(policy, m * out.k);
    out.distances = buffer<T, M>(policy, m * out.k);
    if (out.k != 0) {
      const auto order = query_order(policy, view<const vec3<T>>(points));
      for_each_index(policy, m,
                     detail::nearest_pass<T>{ref(), points.data(), order.data(),
                                             static_cast<std::uint32_t>(out.k), out.indices.data(),
                                             out.distances.data()});
    }
    return out;
  }

 private:
  // Checks the boxes and returns their bounds; throws naming the first invalid box.
  template <class P>
  static detail::box_summary<T> summarise(const P& policy, view<const aabb<T>> boxes,
                                          const char* where) {
    const detail::box_summary<T> none{aabb<T>::empty(), aabb<T>::empty(), detail::no_invalid_box};
    const auto s = transform_reduce(policy, boxes.size(), detail::summarise_box<T>{boxes.data()},
                                    none, detail::combine_summaries{});
    if (s.first_invalid != detail::no_invalid_box) {
      throw_invalid_box(policy, boxes, s.first_invalid, where, "box");
    }
    return s;
  }

  template <class P, class Probe>
  static void check_first_invalid(const P& policy, std::size_t n, Probe probe, const char* where,
                                  const char* what) {
    const auto bad = transform_reduce(policy, n, probe, detail::no_invalid_box, minimum{});
    if (bad == detail::no_invalid_box) return;
    if constexpr (std::is_same_v<Probe, detail::invalid_box_index<T>>) {
      throw_invalid_box(policy, view<const aabb<T>>(probe.boxes, n), bad, where, what);
    } else {
      throw error(where, std::string(what) + " " + std::to_string(bad)
                             + " has a coordinate that is NaN or infinite");
    }
  }

  // Fetches box i to say what is wrong with it.
  template <class P>
  [[noreturn]] static void throw_invalid_box(const P& policy, view<const aabb<T>> boxes,
                                             std::uint32_t i, const char* where, const char* what) {
    const aabb<T> b = to_host(policy, boxes.subview(i, 1))[0];
    const std::string name = std::string(what) + " " + std::to_string(i);
    for (int a = 0; a < 3; ++a) {
      if (!detail::finite(b.min[a]) || !detail::finite(b.max[a])) {
        throw error(
            where, name + " has a coordinate that is NaN or infinite on axis " + std::to_string(a));
      }
    }
    for (int a = 0; a < 3; ++a) {
      if (b.max[a] < b.min[a]) {
        throw error(where, name + " has min > max on axis " + std::to_string(a) + " ("
                               + std::to_string(b.min[a]) + " > " + std::to_string(b.max[a]) + ")");
      }
    }
    throw error(where, name + " is not valid");
  }

  static void check_margin(T margin, const char* where) {
    require(detail::finite(margin) && margin >= T(0), where, "margin must be finite and >= 0");
  }

  // offsets[0, m) holds counts; makes it the exclusive scan with offsets[m] = total, returned.
  template <class P>
  static std::size_t scan_counts(const P& policy, buffer<std::size_t, M>& offsets,
                                 const char* where) {
    const std::size_t m = offsets.size() - 1;
    fill(policy, offsets.view().subview(m, 1), std::size_t{0});
    exclusive_scan(policy, offsets, offsets, std::size_t{0});
    std::size_t total = 0;
    copy_any(policy, offsets.view().subview(m, 1), view<std::size_t>(&total, 1));
    policy.synchronize();
    require(total < (std::size_t{1} << 40), where, "result too large");
    return total;
  }

  // Grows the buffers to hold n boxes; allocates every new buffer before replacing any, so a
  // failed allocation leaves the tree as it was.
  template <class P>
  void reserve(const P& policy, std::uint32_t n) {
    if (n <= capacity_) return;
    buffer<detail::lbvh_node<T>, M> nodes(policy, 2 * std::size_t{n} - 1);
    buffer<std::uint64_t, M> codes(policy, n);
    buffer<std::uint32_t, M> order(policy, n);
    buffer<std::int32_t, M> scratch(policy, 4 * (std::size_t{n} - 1));
    buffer<std::int32_t, M> root(policy, 1);
    nodes_ = std::move(nodes);
    codes_ = std::move(codes);
    order_ = std::move(order);
    scratch_ = std::move(scratch);
    root_ = std::move(root);
    capacity_ = n;
  }

  detail::build_scratch scratch() noexcept {
    std::int32_t* s = scratch_.data();
    const std::size_t c = capacity_ == 0 ? 0 : capacity_ - 1;
    return {s, s + c, s + 2 * c, s + 3 * c, root_.data()};
  }

  // Batches of at least this many queries run in the Morton order of their centres: neighbouring
  // threads then share tree paths and cache lines (several times faster for large batches).
  static constexpr std::size_t sorted_query_threshold = 512;

  // The thread order of a query batch (an empty buffer, i.e. a null order, for small batches).
  template <class P, class Q>
  buffer<std::uint32_t, M> query_order(const P& policy, view<const Q> queries) const {
    const std::size_t m = queries.size();
    if (m < sorted_query_threshold || size_ < 2) return {};
    buffer<std::uint64_t, M> codes(policy, m);
    buffer<std::uint32_t, M> order(policy, m);
    for_each_index(policy, m,
                   detail::query_morton_pass<T, Q>{queries.data(), codes.data(), order.data(), lo_,
                                                   inv_extent_});
    sort_by_key(policy, codes, order);
    return order;
  }

  // Bottom-up topology and box fitting over the sorted order (arrivals already cleared).
  template <class P>
  void fit(const P& policy, view<const aabb<T>> boxes, std::uint32_t n) {
    for_each_index(policy, n,
                   detail::bottom_up_pass<T>{boxes.data(), codes_.data(), order_.data(),
                                             nodes_.data(), scratch(), n});
  }

  buffer<detail::lbvh_node<T>, M> nodes_;
  buffer<std::uint64_t, M> codes_;
  buffer<std::uint32_t, M> order_;
  buffer<std::int32_t, M> scratch_;
  buffer<std::int32_t, M> root_;
  std::uint32_t capacity_ = 0;
  std::size_t size_ = 0;
  aabb<T> bounds_ = aabb<T>::empty();
  vec3<T> lo_{};          // the Morton frame of the last build: the centres' lower corner
  vec3<T> inv_extent_{};  // and the reciprocal extents
};

}  // namespace disc

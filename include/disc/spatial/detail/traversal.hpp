// disc::lbvh_ref: the trivially copyable, device-callable view of a built lbvh and its
// traversals (stackless overlap search over ropes, short-stack k-nearest search).
#pragma once

#include <disc/spatial/aabb.hpp>
#include <disc/spatial/detail/lbvh_build.hpp>

#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <utility>

namespace disc {

namespace detail {
/// Depth bound of the k-nearest stack. Split keys strictly decrease from a node to its children
/// and take at most 95 values (morton.hpp), so no root-to-leaf path has more than 95 internal
/// nodes; the stack holds at most one deferred sibling per internal node of the current path.
inline constexpr int nearest_stack_size = 96;

// (distance, index) in lexicographic order: the order of nearest results, ties to the smaller
// index.
template <class T>
DISC_HD constexpr bool closer(T da, std::uint32_t ia, T db, std::uint32_t ib) noexcept {
  return da < db || (da == db && ia < ib);
}

// Restores the max-heap (by `closer`) of [0, count) below position `at`.
template <class T>
DISC_HD void sift_down(std::uint32_t* idx, T* dist, std::uint32_t at, std::uint32_t count) {
  for (;;) {
    std::uint32_t big = at;
    const std::uint32_t a = 2 * at + 1, b = a + 1;
    if (a < count && closer(dist[big], idx[big], dist[a], idx[a])) big = a;
    if (b < count && closer(dist[big], idx[big], dist[b], idx[b])) big = b;
    if (big == at) return;
    const T d = dist[at];
    dist[at] = dist[big];
    dist[big] = d;
    const std::uint32_t i = idx[at];
    idx[at] = idx[big];
    idx[big] = i;
    at = big;
  }
}
}  // namespace detail

/// A non-owning view of a built `disc::lbvh<T, M>` (from `lbvh::ref()`), trivially copyable and
/// callable in CUDA kernels (device trees) and host loops (host trees), for fused kernels that
/// act on every hit without materialising a result list. Valid while the tree is alive and not
/// rebuilt or refit; traversals may run concurrently.
template <class T>
class lbvh_ref {
 public:
  lbvh_ref() = default;
  lbvh_ref(const detail::lbvh_node<T>* nodes, const std::int32_t* root, std::uint32_t n)
      : nodes_(nodes), root_(root), n_(n) {}

  /// The number of boxes in the tree.
  DISC_HD std::uint32_t size() const noexcept { return n_; }

  /// Depth-first traversal without a stack: visits every subtree whose box satisfies
  /// `descend(box)` and calls `f(index)` for each leaf box that does (`index` is the box's
  /// position in the array the tree was built from). `f` returns void, or bool where false ends
  /// the traversal early. Hits arrive in Morton order, not index order.
  template <class Descend, class F>
  DISC_HD void traverse(Descend&& descend, F&& f) const {
    if (n_ == 0) return;
    walk(*root_, detail::rope_end, descend, f);
  }

  /// Part `part` of 2^depth (depth < 32) of `traverse`: the subtree reached from the root by the
  /// bits of `part`, high bit first (0 left, 1 right); where a leaf ends the path early, the part
  /// whose remaining bits are 0 takes it. The parts together make the same calls as `traverse`,
  /// each once, so one long traversal (a large query box) can be spread over 2^depth threads.
  /// An `f` that returns false ends only its own part.
  template <class Descend, class F>
  DISC_HD void traverse_part(std::uint32_t part, std::uint32_t depth, Descend&& descend,
                             F&& f) const {
    if (n_ == 0) return;
    const auto first_leaf = static_cast<std::int32_t>(n_ - 1);
    std::int32_t node = *root_;
    for (std::uint32_t level = 0; level < depth; ++level) {
      const std::uint32_t rest = depth - level;  // bits of `part` not yet followed
      if (node >= first_leaf) {
        if ((part & ((std::uint32_t{1} << rest) - 1)) != 0) return;
        break;
      }
      if (!descend(nodes_[node].box)) return;
      const std::int32_t left = nodes_[node].left;
      node = (part >> (rest - 1)) & 1 ? nodes_[left].rope : left;
    }
    walk(node, nodes_[node].rope, descend, f);
  }

  /// Calls `f(index)` for every tree box that intersects the closed box `query` (touching counts);
  /// `f` may return bool to stop early as in `traverse`.
  template <class F>
  DISC_HD void for_each_overlap(const aabb<T>& query, F&& f) const {
    traverse([&](const aabb<T>& b) { return intersects(b, query); }, std::forward<F>(f));
  }

  /// The min(k, size()) boxes nearest to `p` by squared box distance (0 inside a box), ties to the
  /// smaller index, written to `indices[0, m)` and `distances[0, m)` (squared) in ascending
  /// order; returns m. Both arrays must hold k entries; they are the search's heap.
  DISC_HD std::uint32_t nearest(const vec3<T>& p, std::uint32_t k, std::uint32_t* indices,
                                T* distances) const {
    if (n_ == 0 || k == 0) return 0;
    std::uint32_t count = 0;
    const auto first_leaf = static_cast<std::int32_t>(n_ - 1);
    struct entry {
      std::int32_t node;
      T dist;
    } stack[detail::nearest_stack_size];
    int top = 0;
    std::int32_t node = *root_;
    T d = distance_squared(nodes_[node].box, p);
    for (;;) {
      if (count < k || !(distances[0] < d)) {
        if (node >= first_leaf) {
          offer(static_cast<std::uint32_t>(nodes_[node].left), d, k, count, indices, distances);
        } else {
          std::int32_t a = nodes_[node].left, b = nodes_[a].rope;
          T da = distance_squared(nodes_[a].box, p), db = distance_squared(nodes_[b].box, p);
          if (db < da) {
            const std::int32_t t = a;
            a = b;
            b = t;
            const T dt = da;
            da = db;
            db = dt;
          }
          if (count < k || !(distances[0] < db)) stack[top++] = {b, db};
          node = a;
          d = da;
          continue;
        }
      }
      if (top == 0) break;
      --top;
      node = stack[top].node;
      d = stack[top].dist;
    }
    // Heap sort: the max-heap becomes ascending order.
    for (std::uint32_t end = count; end > 1; --end) {
      const T dt = distances[0];
      distances[0] = distances[end - 1];
      distances[end - 1] = dt;
      const std::uint32_t it = indices[0];
      indices[0] = indices[end - 1];
      indices[end - 1] = it;
      detail::sift_down(indices, distances, 0, end - 1);
    }
    return count;
  }

 private:
  // The rope traversal from `node` until `end`: the subtree of node when end is its rope.
  template <class Descend, class F>
  DISC_HD void walk(std::int32_t node, std::int32_t end, Descend& descend, F& f) const {
    const auto first_leaf = static_cast<std::int32_t>(n_ - 1);
    while (node != end) {
      const detail::lbvh_node<T>& nd = nodes_[node];
      if (descend(nd.box)) {
        if (node < first_leaf) {
          node = nd.left;
          continue;
        }
        const auto index = static_cast<std::uint32_t>(nd.left);
        if constexpr (std::is_same_v<decltype(f(index)), bool>) {
          if (!f(index)) return;
        } else {
          f(index);
        }
      }
      node = nd.rope;
    }
  }

  // Offers a leaf to the bounded max-heap of the k best (distance, index) pairs.
  DISC_HD static void offer(std::uint32_t index, T d, std::uint32_t k, std::uint32_t& count,
                            std::uint32_t* idx, T* dist) {
    if (count < k) {
      std::uint32_t at = count++;
      while (at > 0) {
        const std::uint32_t up = (at - 1) / 2;
        if (!detail::closer(dist[up], idx[up], d, index)) break;
        dist[at] = dist[up];
        idx[at] = idx[up];
        at = up;
      }
      dist[at] = d;
      idx[at] = index;
    } else if (detail::closer(d, index, dist[0], idx[0])) {
      dist[0] = d;
      idx[0] = index;
      detail::sift_down(idx, dist, 0, count);
    }
  }

  const detail::lbvh_node<T>* nodes_ = nullptr;
  const std::int32_t* root_ = nullptr;
  std::uint32_t n_ = 0;
};

}  // namespace disc

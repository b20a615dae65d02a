// The LBVH build: input check and scene bounds, Morton codes, Apetrei's bottom-up construction
// of the Karras radix tree with box fitting, and the ropes of the stackless traversal.
//
// Layout (as in ArborX): 2n - 1 nodes, internal nodes at [0, n - 1) indexed by their split (the
// internal node between sorted leaves s and s + 1 is node s), leaves at [n - 1, 2n - 1) in Morton
// order. A node stores its box, `left` (an internal node's left child; a leaf's primitive index)
// and `rope`, the node that follows its subtree in depth-first order (-1 after the last). The
// right child of an internal node is the rope of its left child.
#pragma once

#include <disc/core/atomic.hpp>
#include <disc/spatial/aabb.hpp>
#include <disc/spatial/detail/morton.hpp>

#include <cstddef>
#include <cstdint>

namespace disc::detail {

/// One BVH node (see the layout above). 32 bytes for float, 64 for double.
template <class T>
struct alignas(16) lbvh_node {
  aabb<T> box;
  std::int32_t left;
  std::int32_t rope;
};

inline constexpr std::int32_t rope_end = -1;
inline constexpr std::uint32_t no_invalid_box = 0xffffffffu;

/// What one pass over the input learns: the bounds of the boxes and of their centres, and the
/// first invalid box (no_invalid_box if none).
template <class T>
struct box_summary {
  aabb<T> bounds;
  aabb<T> centres;
  std::uint32_t first_invalid;
};

template <class T>
struct summarise_box {
  const aabb<T>* boxes;
  DISC_HD box_summary<T> operator()(std::size_t i) const {
    const aabb<T> b = boxes[i];
    if (!is_valid(b)) return {aabb<T>::empty(), aabb<T>::empty(), static_cast<std::uint32_t>(i)};
    const vec3<T> c = centroid(b);
    return {b, aabb<T>{c, c}, no_invalid_box};
  }
};

struct combine_summaries {
  template <class T>
  DISC_HD box_summary<T> operator()(const box_summary<T>& a, const box_summary<T>& b) const {
    return {merge(a.bounds, b.bounds), merge(a.centres, b.centres),
            a.first_invalid < b.first_invalid ? a.first_invalid : b.first_invalid};
  }
};

/// The scratch of one build: per internal node an arrival counter, the range ends that its two
/// children report, and its right child; `root` is the root node. All arrays have n - 1 entries.
struct build_scratch {
  std::int32_t* arrivals;
  std::int32_t* first;
  std::int32_t* last;
  std::int32_t* right;
  std::int32_t* root;
};

/// codes[i] = Morton code of box i's centre, order[i] = i; clears the arrival counters.
template <class T>
struct morton_pass {
  const aabb<T>* boxes;
  std::uint64_t* codes;
  std::uint32_t* order;
  std::int32_t* arrivals;
  vec3<T> lo;
  vec3<T> inv_extent;
  std::uint32_t n;
  DISC_HD void operator()(std::size_t i) const {
    codes[i] = morton63(centroid(boxes[i]), lo, inv_extent);
    order[i] = static_cast<std::uint32_t>(i);
    if (i + 1 < n) arrivals[i] = 0;
  }
};

inline DISC_HD vec3<float> centre_of(const vec3<float>& p) noexcept {
  return p;
}
inline DISC_HD vec3<double> centre_of(const vec3<double>& p) noexcept {
  return p;
}
template <class T>
DISC_HD vec3<T> centre_of(const aabb<T>& b) noexcept {
  return centroid(b);
}

/// Morton codes of query centres (boxes or points) over the tree's scene, and order[i] = i: a
/// sort by these codes lets neighbouring threads walk similar paths (as ArborX does).
template <class T, class Q>
struct query_morton_pass {
  const Q* queries;
  std::uint64_t* codes;
  std::uint32_t* order;
  vec3<T> lo;
  vec3<T> inv_extent;
  DISC_HD void operator()(std::size_t i) const {
    codes[i] = morton63(centre_of(queries[i]), lo, inv_extent);
    order[i] = static_cast<std::uint32_t>(i);
  }
};

/// Clears the arrival counters before a refit.
struct clear_arrivals {
  std::int32_t* arrivals;
  DISC_HD void operator()(std::size_t i) const { arrivals[i] = 0; }
};

/// Apetrei's bottom-up build (2014), one thread per sorted leaf s. A thread climbs from its leaf;
/// the subtree [l, r] it holds is the left child of node r when split r is lower in the tree
/// than split l - 1 (smaller split key), else the right child of node l - 1. At each parent the
/// first child to arrive stops; the second, which then sees what the first published (the
/// acq_rel counter orders it), fits the parent's box and climbs on. The same pass refits: the
/// topology it writes depends only on the codes, so rerunning it with new boxes rewrites it
/// unchanged.
template <class T>
struct bottom_up_pass {
  const aabb<T>* boxes;
  const std::uint64_t* codes;
  const std::uint32_t* order;
  lbvh_node<T>* nodes;
  build_scratch scratch;
  std::uint32_t n;

  DISC_HD void operator()(std::size_t leaf) const {
    const auto s = static_cast<std::uint32_t>(leaf);
    auto current = static_cast<std::int32_t>(n - 1 + s);
    aabb<T> box = boxes[order[s]];
    nodes[current].box = box;
    nodes[current].left = static_cast<std::int32_t>(order[s]);
    std::uint32_t l = s, r = s;
    while (l != 0 || r != n - 1) {
      const bool is_left = l == 0 || (r != n - 1 && split_key(codes, r) < split_key(codes, l - 1));
      const std::int32_t parent = static_cast<std::int32_t>(is_left ? r : l - 1);
      if (is_left) {
        nodes[parent].left = current;
        scratch.first[parent] = static_cast<std::int32_t>(l);
      } else {
        scratch.right[parent] = current;
        scratch.last[parent] = static_cast<std::int32_t>(r);
      }
      if (atomic_fetch_add(scratch.arrivals[parent], 1, memory_order_acq_rel) == 0) return;
      std::int32_t sibling;
      if (is_left) {
        r = static_cast<std::uint32_t>(scratch.last[parent]);
        sibling = scratch.right[parent];
      } else {
        l = static_cast<std::uint32_t>(scratch.first[parent]);
        sibling = nodes[parent].left;
      }
      box = merge(box, nodes[sibling].box);
      nodes[parent].box = box;
      current = parent;
    }
    *scratch.root = current;
  }
};

/// rope(node) = the right child of the internal node split at the node's last leaf r (all nodes
/// ending at r share it), or rope_end when r is the last leaf.
template <class T>
struct rope_pass {
  lbvh_node<T>* nodes;
  const std::int32_t* last;
  const std::int32_t* right;
  std::uint32_t n;
  DISC_HD void operator()(std::size_t k) const {
    const std::int64_t internal = static_cast<std::int64_t>(n) - 1;
    const std::int64_t r =
        static_cast<std::int64_t>(k) < internal ? last[k] : static_cast<std::int64_t>(k) - internal;
    nodes[k].rope = r == internal ? rope_end : right[r];
  }
};

}  // namespace disc::detail

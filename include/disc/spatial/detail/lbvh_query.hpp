// The bulk queries' passes: input checks, CSR count and fill passes with per-query sorting, the
// self-overlap pair passes and the k-nearest pass. One thread per query on either backend.
#pragma once

#include <disc/spatial/aabb.hpp>
#include <disc/spatial/detail/lbvh_build.hpp>
#include <disc/spatial/detail/traversal.hpp>

#include <cstddef>
#include <cstdint>

namespace disc {

/// One pair of intersecting tree boxes, `first < second`, as indices into the build's array.
struct index_pair {
  std::uint32_t first;
  std::uint32_t second;
  friend DISC_HD constexpr bool operator==(const index_pair& a, const index_pair& b) noexcept {
    return a.first == b.first && a.second == b.second;
  }
};

namespace detail {

/// i if element i of the input is not valid (box: is_valid; point: finite), else no_invalid_box;
/// reduced with disc::minimum to the first bad index.
template <class T>
struct invalid_box_index {
  const aabb<T>* boxes;
  DISC_HD std::uint32_t operator()(std::size_t i) const {
    return is_valid(boxes[i]) ? no_invalid_box : static_cast<std::uint32_t>(i);
  }
};
template <class T>
struct invalid_point_index {
  const vec3<T>* points;
  DISC_HD std::uint32_t operator()(std::size_t i) const {
    const vec3<T> p = points[i];
    return finite(p.x) && finite(p.y) && finite(p.z) ? no_invalid_box
                                                     : static_cast<std::uint32_t>(i);
  }
};

struct index_less {
  DISC_HD bool operator()(std::uint32_t a, std::uint32_t b) const { return a < b; }
};
struct pair_second_less {
  DISC_HD bool operator()(const index_pair& a, const index_pair& b) const {
    return a.second < b.second;
  }
};

// Sorts a[0, n) in place by `less`: insertion sort for short runs (the usual case: a few hits per
// query), heap sort beyond, so a thread's work stays O(n log n) for any result size.
template <class V, class Less>
DISC_HD void sort_range(V* a, std::size_t n, Less less) {
  if (n <= 16) {
    for (std::size_t i = 1; i < n; ++i) {
      const V v = a[i];
      std::size_t j = i;
      for (; j > 0 && less(v, a[j - 1]); --j)
        a[j] = a[j - 1];
      a[j] = v;
    }
    return;
  }
  auto sift = [&](std::size_t at, std::size_t count) {
    for (;;) {
      std::size_t big = at;
      const std::size_t l = 2 * at + 1, r = l + 1;
      if (l < count && less(a[big], a[l])) big = l;
      if (r < count && less(a[big], a[r])) big = r;
      if (big == at) return;
      const V t = a[at];
      a[at] = a[big];
      a[big] = t;
      at = big;
    }
  };
  for (std::size_t i = n / 2; i-- > 0;)
    sift(i, n);
  for (std::size_t end = n; end > 1; --end) {
    const V t = a[0];
    a[0] = a[end - 1];
    a[end - 1] = t;
    sift(0, end - 1);
  }
}

/// counts[q] = the number of tree boxes that intersect query q grown by `margin`.
template <class T>
struct overlap_count_pass {
  lbvh_ref<T> tree;
  const aabb<T>* queries;
  const std::uint32_t* order;  // the order of the threads' queries, or null for 0, 1, ...
  T margin;
  std::size_t* counts;
  DISC_HD void operator()(std::size_t t) const {
    const std::size_t q = order != nullptr ? order[t] : t;
    std::size_t c = 0;
    tree.for_each_overlap(inflate(queries[q], margin), [&](std::uint32_t) { ++c; });
    counts[q] = c;
  }
};

/// Writes query q's hits to indices[offsets[q], offsets[q + 1]) ascending.
template <class T>
struct overlap_fill_pass {
  lbvh_ref<T> tree;
  const aabb<T>* queries;
  const std::uint32_t* order;
  T margin;
  const std::size_t* offsets;
  std::uint32_t* indices;
  DISC_HD void operator()(std::size_t t) const {
    const std::size_t q = order != nullptr ? order[t] : t;
    std::uint32_t* out = indices + offsets[q];
    std::size_t c = 0;
    tree.for_each_overlap(inflate(queries[q], margin), [&](std::uint32_t j) { out[c++] = j; });
    sort_range(out, c, index_less{});
  }
};

/// Self overlaps, one thread per leaf (Morton order, so neighbouring threads walk similar
/// paths): counts[i] = the number of boxes j > i that intersect box i grown by `margin`.
template <class T>
struct self_count_pass {
  lbvh_ref<T> tree;
  const lbvh_node<T>* leaves;
  T margin;
  std::size_t* counts;
  DISC_HD void operator()(std::size_t s) const {
    const auto i = static_cast<std::uint32_t>(leaves[s].left);
    std::size_t c = 0;
    tree.for_each_overlap(inflate(leaves[s].box, margin), [&](std::uint32_t j) { c += j > i; });
    counts[i] = c;
  }
};

/// Writes the pairs (i, j > i) of box i to pairs[offsets[i], offsets[i + 1]) ordered by j.
template <class T>
struct self_fill_pass {
  lbvh_ref<T> tree;
  const lbvh_node<T>* leaves;
  T margin;
  const std::size_t* offsets;
  index_pair* pairs;
  DISC_HD void operator()(std::size_t s) const {
    const auto i = static_cast<std::uint32_t>(leaves[s].left);
    index_pair* out = pairs + offsets[i];
    std::size_t c = 0;
    tree.for_each_overlap(inflate(leaves[s].box, margin), [&](std::uint32_t j) {
      if (j > i) out[c++] = index_pair{i, j};
    });
    sort_range(out, c, pair_second_less{});
  }
};

/// The k nearest boxes of point q into indices/distances[q * k, (q + 1) * k).
template <class T>
struct nearest_pass {
  lbvh_ref<T> tree;
  const vec3<T>* points;
  const std::uint32_t* order;
  std::uint32_t k;
  std::uint32_t* indices;
  T* distances;
  DISC_HD void operator()(std::size_t t) const {
    const std::size_t q = order != nullptr ? order[t] : t;
    tree.nearest(points[q], k, indices + q * k, distances + q * k);
  }
};

}  // namespace detail
}  // namespace disc

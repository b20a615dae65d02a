// The components of disc::dbscan's core points: a union-find over the sorted grid that skips
// most of the neighbour pairs (the scheme of Afforest, Sutton et al. 2018, adapted to a grid).
//
// Uniting every pair of core neighbours makes tens of thousands of threads CAS and halve paths
// on the few roots of a frame's large components; those same-address atomics, not the neighbour
// scan, were 90 % of the pass on an H200. So the pairs are taken in three rounds:
//   1. each core point hooks under the first core point within eps before it in its own cell
//      (a plain store of its own parent: the forest needs no atomics), then the first two core
//      points of each cell link to one core point within eps in each neighbouring cell: a
//      sparse subgraph whose components already span most surfaces;
//   2. per segment, the most common root among 64 evenly spaced points is that segment's
//      largest component, and its points are skipped;
//   3. every other core point unites with all its core neighbours within eps.
// Round 3 is exact: an edge between a skipped point and another is seen from the other side, and
// a point reads as skipped only when it already is in the skipped set (sets only grow).
// Everything runs on sorted positions, where neighbours are near in memory; the roots are then
// renamed to the smallest input index of their component, the numbering dbscan documents.
#pragma once

#include <disc/cluster/detail/grid.hpp>
#include <disc/cluster/detail/union_find.hpp>

#include <cstdint>

namespace disc::detail {

/// How rounds 1 and 3 spread a point's columns over threads: on a GPU one thread per (point,
/// column), since one thread per point left a few thousand long threads for the whole device;
/// on the host one per point, which saves repeating a point's checks per column.
struct column_split {
  std::uint32_t tasks = 1;  ///< threads per point: 1 or the number of tasks
  /// Point j of thread t, and the first and last + 1 of its tasks in [0, all).
  DISC_HD std::uint32_t point(std::size_t t) const { return static_cast<std::uint32_t>(t / tasks); }
  DISC_HD int first(std::size_t t) const { return tasks == 1 ? 0 : static_cast<int>(t % tasks); }
  DISC_HD int last(std::size_t t, int all) const { return tasks == 1 ? all : first(t) + 1; }
};

/// Round 1's forest, one thread per sorted point: parent[j] = the first core point within eps
/// before core point j in its cell, else j. Each thread writes its own entry only, and to a
/// smaller index (union_find.hpp's invariant), so no atomics: uniting the cells' points pairwise
/// had thousands of threads CAS on a frame's few large roots. Most cells become stars.
struct hook_in_cell {
  grid_ref g;
  double eps2;
  view<const std::uint8_t> sorted_core;
  view<std::uint32_t> parent;
  DISC_HD void operator()(std::size_t t) const {
    const auto j = static_cast<std::uint32_t>(t);
    std::uint32_t to = j;
    if (sorted_core[j]) {
      const vec3f p = g.points[j];
      for (std::uint32_t k = g.cell_start[g.cell_of[j]]; k < j; ++k)
        if (sorted_core[k] && within_eps(p, g.points[k], eps2)) {
          to = k;
          break;
        }
    }
    parent[j] = to;
  }
};

/// Round 1's links between cells, over columns c < 9 of sorted point j: the first `reps` core
/// points of a cell link to the first core point within eps in column c outside their cell
/// (column 4 holds the z-1, z and z+1 cells).
struct link_sparse_neighbours {
  static constexpr std::uint32_t reps = 2;
  grid_ref g;
  double eps2;
  view<const std::uint8_t> sorted_core;
  view<std::uint32_t> parent;
  column_split split;

  DISC_HD bool link_first(std::uint32_t j, vec3f p, std::uint32_t b, std::uint32_t e) const {
    for (std::uint32_t k = b; k < e; ++k) {
      if (sorted_core[k] && within_eps(p, g.points[k], eps2)) {
        uf_unite(parent, j, k);
        return true;
      }
    }
    return false;
  }
  DISC_HD void operator()(std::size_t t) const {
    const std::uint32_t j = split.point(t);
    if (!sorted_core[j]) return;
    const std::uint32_t cell = g.cell_of[j], cb = g.cell_start[cell], ce = g.cell_start[cell + 1];
    if (j - cb >= reps) return;
    const vec3f p = g.points[j];
    for (int c = split.first(t), end = split.last(t, 9); c < end; ++c) {
      std::uint32_t b = 0, e = 0;
      g.column(j, c, b, e);
      if (c != 4) {
        link_first(j, p, b, e);
      } else if (!link_first(j, p, b, cb)) {
        link_first(j, p, ce, e);
      }
    }
  }
};

/// Round 2, one thread per (segment, sample): the segment's samples are 64 evenly spaced sorted
/// positions; the sample whose root is most common among them wins an atomic maximum of
/// (count << 32 | root). Segment s holds sorted positions [offsets[s], offsets[s + 1]).
struct vote_largest_root {
  static constexpr std::uint32_t samples = 64;
  view<const std::uint32_t> offsets;
  view<const std::uint8_t> sorted_core;
  view<const std::uint32_t> parent;  // flattened
  view<std::uint64_t> vote;

  DISC_HD std::uint32_t sample(std::uint32_t b, std::uint32_t len, std::uint32_t t) const {
    return b + static_cast<std::uint32_t>(std::uint64_t(len) * (2 * t + 1) / (2 * samples));
  }
  DISC_HD void operator()(std::size_t i) const {
    const auto s = static_cast<std::uint32_t>(i / samples), t = std::uint32_t(i % samples);
    const std::uint32_t b = offsets[s], len = offsets[s + 1] - b;
    if (len == 0) return;
    const std::uint32_t j = sample(b, len, t);
    if (!sorted_core[j]) return;
    const std::uint32_t root = parent[j];
    std::uint64_t count = 0;
    for (std::uint32_t u = 0; u < samples; ++u) {
      const std::uint32_t q = sample(b, len, u);
      count += sorted_core[q] && parent[q] == root;
    }
    atomic_fetch_max(vote[s], (count << 32) | root);
  }
};

/// Round 3 over columns c < 9 of sorted point j: core point j, unless it is in its segment's
/// voted component, unites with every core point within eps in column c. Equal parents mean one
/// set already, so most pairs stop at two loads; they are compared before the distance, which is
/// the dearer test on the host.
struct unite_unskipped {
  grid_ref g;
  double eps2;
  view<const std::uint8_t> sorted_core;
  view<const std::uint64_t> vote;
  view<std::uint32_t> parent;
  column_split split;

  DISC_HD void operator()(std::size_t t) const {
    const std::uint32_t j = split.point(t);
    const std::uint64_t v = vote[g.cell_seg[g.cell_of[j]]];
    if (!sorted_core[j] || (v != 0 && atomic_load(parent[j]) == std::uint32_t(v))) return;
    const vec3f p = g.points[j];
    for (int c = split.first(t), end = split.last(t, 9); c < end; ++c) {
      std::uint32_t b = 0, e = 0;
      g.column(j, c, b, e);
      for (std::uint32_t k = b; k < e; ++k) {
        if (k == j || !sorted_core[k] || atomic_load(parent[j]) == atomic_load(parent[k])) continue;
        if (within_eps(p, g.points[k], eps2)) uf_unite(parent, j, k);
      }
    }
  }
};

/// first[root] = min(first[root], the input index of sorted point j): the component's name.
struct min_input_index {
  view<const std::uint32_t> order, sorted_root;
  view<std::uint32_t> first;
  DISC_HD void operator()(std::size_t j) const {
    // Sorted neighbours share roots: the warp combines them, one atomic a root.
    atomic_min_combined(first[sorted_root[j]], order[j]);
  }
};

/// parent[order[j]] = the name of sorted point j's component.
struct write_input_root {
  view<const std::uint32_t> order, sorted_root, first;
  view<std::uint32_t> parent;
  DISC_HD void operator()(std::size_t j) const { parent[order[j]] = first[sorted_root[j]]; }
};

/// Unites every pair of core points within eps; afterwards parent[i] is the smallest input index
/// of core point i's component (non-core: parent[i] = i). `offsets` are the segments' CSR offsets,
/// which are also their ranges of sorted positions. `per_column` picks the thread layout of
/// column_split (the default suits the backend; both give the same result).
template <class P, class M = memory_space_t<P>>
void dbscan_unite_cores(const P& policy, grid_ref g, double eps2,
                        view<const std::uint8_t> sorted_core, view<const std::uint32_t> offsets,
                        view<std::uint32_t> parent, bool per_column = is_cuda_policy_v<P>) {
  const std::size_t n = parent.size(), n_seg = offsets.size() - 1;
  buffer<std::uint32_t, M> root(policy, n), name(policy, n);
  buffer<std::uint64_t, M> vote(policy, n_seg);
  auto r = root.view();
  for_each_indices(policy, index_loop{n, hook_in_cell{g, eps2, sorted_core, r}},
                   fill_loop(vote, std::uint64_t{0}), fill_loop(name, ~std::uint32_t{0}));
  const column_split split{per_column ? 9u : 1u};
  for_each_index(policy, n * split.tasks, link_sparse_neighbours{g, eps2, sorted_core, r, split});
  uf_flatten(policy, r);
  for_each_index(policy, n_seg * vote_largest_root::samples,
                 vote_largest_root{offsets, sorted_core, r, vote.view()});
  for_each_index(policy, n * split.tasks,
                 unite_unskipped{g, eps2, sorted_core, vote.view(), r, split});
  uf_flatten(policy, r);
  for_each_index(policy, n, min_input_index{g.order, r, name.view()});
  for_each_index(policy, n, write_input_root{g.order, r, name.view(), parent});
}

}  // namespace disc::detail

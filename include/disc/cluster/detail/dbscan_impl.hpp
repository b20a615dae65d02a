// The passes of disc::dbscan over the sorted grid: core flags, component numbering, border
// assignment and the per-segment summary (the unions of core neighbours: dbscan_union.hpp).
#pragma once

#include <disc/cluster/detail/dbscan_union.hpp>
#include <disc/cluster/detail/grid.hpp>
#include <disc/core/detail/csr.hpp>
#include <disc/core/detail/segmented_reduce.hpp>

#include <cstdint>
#include <limits>

namespace disc::detail {

/// Task t of column_split: counts[t] = the points within eps of sorted point split.point(t) in
/// the task's columns, counted up to min_points.
struct count_column_neighbours {
  grid_ref g;
  double eps2;
  std::uint32_t min_points;
  view<std::uint32_t> counts;
  column_split split;
  DISC_HD void operator()(std::size_t t) const {
    const std::uint32_t j = split.point(t);
    const vec3f p = g.points[j];
    std::uint32_t count = 0;
    for (int c = split.first(t), end = split.last(t, 9); c < end && count < min_points; ++c) {
      std::uint32_t b = 0, e = 0;
      g.column(j, c, b, e);
      for (std::uint32_t k = b; k < e && count < min_points; ++k)
        count += within_eps(p, g.points[k], eps2) ? 1u : 0u;
    }
    counts[t] = count;
  }
};

/// core[order[j]] = sorted_core[j] = whether sorted point j's tasks counted min_points.
struct write_core_flag {
  view<const std::uint32_t> order, counts;
  std::uint32_t tasks, min_points;
  view<std::uint8_t> core, sorted_core;
  DISC_HD void operator()(std::size_t j) const {
    std::uint64_t count = 0;
    for (std::uint32_t t = 0; t < tasks; ++t)
      count += counts[j * tasks + t];
    const std::uint8_t is_core = count >= min_points ? 1 : 0;
    core[order[j]] = is_core;
    sorted_core[j] = is_core;
  }
};

/// core[order[j]] = sorted_core[j] = 1 when sorted point j has at least min_points points within
/// eps (itself included). Counting stops at min_points. The sorted copy keeps the neighbour loops
/// below reading flags in the order they visit points. `per_column` picks the thread layout of
/// column_split: on a GPU, one thread a point left the sparse points' full scans of nine columns
/// to a few long threads that the frame's front end waited for (34 us on an H200).
template <class P, class M = memory_space_t<P>>
void dbscan_core_flags(const P& policy, grid_ref g, double eps2, std::uint32_t min_points,
                       view<std::uint8_t> core, view<std::uint8_t> sorted_core,
                       bool per_column = is_cuda_policy_v<P>) {
  const std::size_t n = g.points.size();
  const column_split split{per_column ? 9u : 1u};
  buffer<std::uint32_t, M> counts(policy, n * split.tasks);
  for_each_index(policy, counts.size(),
                 count_column_neighbours{g, eps2, min_points, counts.view(), split});
  for_each_index(
      policy, n,
      write_core_flag{g.order, counts.view(), split.tasks, min_points, core, sorted_core});
}

/// Writes rank[i] = 1 where point i (< n) is a core point and its component's root.
struct write_component_head {
  std::size_t n;
  view<const std::uint8_t> core;
  view<const std::uint32_t> parent;
  view<std::uint32_t> rank;
  DISC_HD void operator()(std::size_t i) const {
    rank[i] = (i < n && core[i] && parent[i] == i) ? 1u : 0u;
  }
};

/// Writes cluster_offset[s] = the components before segment s's first point offsets[s].
struct write_cluster_offset {
  view<const std::uint32_t> rank, offsets;
  view<std::int32_t> cluster_offset;
  DISC_HD void operator()(std::size_t s) const {
    cluster_offset[s] = static_cast<std::int32_t>(rank[offsets[s]]);
  }
};

/// Writes labels[i] = core point i's component number within its segment, -1 for the others.
struct write_core_label {
  view<const std::uint8_t> core;
  view<const std::uint32_t> rank, parent, seg, offsets;
  view<std::int32_t> labels;
  DISC_HD void operator()(std::size_t i) const {
    labels[i] = core[i] ? static_cast<std::int32_t>(rank[parent[i]] - rank[offsets[seg[i]]]) : -1;
  }
};

/// Numbers components per segment in order of their smallest point index: rank[i] (size n + 1)
/// counts the component heads before i; cluster_offset[s] = rank[offsets[s]]. Labels core points.
template <class P>
void dbscan_number(const P& policy, view<const std::uint32_t> parent, view<const std::uint8_t> core,
                   view<const std::uint32_t> seg, view<const std::uint32_t> offsets,
                   view<std::uint32_t> rank, view<std::int32_t> cluster_offset,
                   view<std::int32_t> labels) {
  const std::size_t n = parent.size();
  for_each_index(policy, n + 1, write_component_head{n, core, parent, rank});
  exclusive_scan(policy, rank, rank, std::uint32_t{0});
  // Labels subtract their segment's offset, so they read rank[offsets[s]] rather than the
  // offsets written in the same launch.
  for_each_indices(policy,
                   index_loop{offsets.size(), write_cluster_offset{rank, offsets, cluster_offset}},
                   index_loop{n, write_core_label{core, rank, parent, seg, offsets, labels}});
}

/// Task t of column_split, for a border sorted point j = split.point(t): best[t] = the smallest
/// label among the core points within eps in the task's columns (int32 max for none).
struct border_label_part {
  grid_ref g;
  double eps2;
  view<const std::uint8_t> sorted_core;
  view<const std::int32_t> labels;
  view<std::int32_t> best;
  column_split split;
  DISC_HD void operator()(std::size_t t) const {
    const std::uint32_t j = split.point(t);
    if (sorted_core[j]) return;
    const vec3f p = g.points[j];
    std::int32_t m = std::numeric_limits<std::int32_t>::max();
    for (int c = split.first(t), end = split.last(t, 9); c < end; ++c) {
      std::uint32_t b = 0, e = 0;
      g.column(j, c, b, e);
      // The distance first: it reads the sorted points in order, the label a scattered load.
      for (std::uint32_t k = b; k < e; ++k)
        if (sorted_core[k] && within_eps(p, g.points[k], eps2)) {
          const std::int32_t l = labels[g.order[k]];
          m = l < m ? l : m;
        }
    }
    best[t] = m;
  }
};

/// Writes border sorted point j's label: the smallest of its tasks' labels, or -1.
struct write_border_label {
  view<const std::uint32_t> order;
  view<const std::uint8_t> sorted_core;
  view<const std::int32_t> best;
  std::uint32_t tasks;
  view<std::int32_t> labels;
  DISC_HD void operator()(std::size_t j) const {
    if (sorted_core[j]) return;
    std::int32_t m = std::numeric_limits<std::int32_t>::max();
    for (std::uint32_t t = 0; t < tasks; ++t)
      m = best[j * tasks + t] < m ? best[j * tasks + t] : m;
    labels[order[j]] = m == std::numeric_limits<std::int32_t>::max() ? -1 : m;
  }
};

/// A border point takes the smallest cluster id among the core points within eps of it; the
/// thread layout as dbscan_core_flags (on a GPU border points were a few long threads too).
template <class P, class M = memory_space_t<P>>
void dbscan_borders(const P& policy, grid_ref g, double eps2, view<const std::uint8_t> sorted_core,
                    view<std::int32_t> labels, bool per_column = is_cuda_policy_v<P>) {
  const std::size_t n = g.points.size();
  const column_split split{per_column ? 9u : 1u};
  buffer<std::int32_t, M> best(policy, n * split.tasks);
  for_each_index(policy, best.size(),
                 border_label_part{g, eps2, sorted_core, labels, best.view(), split});
  for_each_index(policy, n,
                 write_border_label{g.order, sorted_core, best.view(), split.tasks, labels});
}

/// The per-segment summary outputs (see dbscan_result).
struct dbscan_summary_views {
  view<std::int32_t> cluster_count, kept_cluster, kept_points, cluster_points;
  view<std::uint8_t> dropped;
};

/// Adds labelled point i to its cluster's size (clusters numbered across segments).
struct count_cluster_point {
  view<const std::int32_t> labels, cluster_offset;
  view<const std::uint32_t> seg;
  view<std::int32_t> sizes;
  DISC_HD void operator()(std::size_t i) const {
    // Neighbouring points mostly share a cluster: combined in the warp, one atomic a cluster.
    if (labels[i] >= 0) atomic_add_combined(sizes[cluster_offset[seg[i]] + labels[i]], 1);
  }
};

/// Cluster c's size above the complement of its (global) id: the maximum over a segment's
/// clusters is its largest, ties to the smaller id; 0 for a segment without clusters (every
/// cluster has a point).
struct cluster_key {
  view<const std::int32_t> sizes;
  DISC_HD std::uint64_t operator()(std::size_t c) const {
    return (std::uint64_t(sizes[c]) << 32) | (0xFFFFFFFFu - static_cast<std::uint32_t>(c));
  }
};

/// Writes segment s's kept cluster (from its best key, see cluster_key), cluster count and
/// whether it is dropped.
struct write_segment_summary {
  view<const std::int32_t> cluster_offset;
  view<const std::uint32_t> offsets;
  view<const std::uint64_t> best;
  double min_keep_fraction;
  dbscan_summary_views out;
  DISC_HD void operator()(std::size_t s) const {
    const std::uint64_t k = best[s];
    const auto global = static_cast<std::int32_t>(0xFFFFFFFFu - std::uint32_t(k));
    out.kept_cluster[s] = k == 0 ? -1 : global - cluster_offset[s];
    out.kept_points[s] = static_cast<std::int32_t>(k >> 32);
    out.cluster_count[s] = cluster_offset[s + 1] - cluster_offset[s];
    const double points = double(offsets[s + 1] - offsets[s]);
    out.dropped[s] = k == 0 || double(out.kept_points[s]) <= min_keep_fraction * points;
  }
};

/// cluster_offset's values (non-negative) as unsigned offsets; reading an int32_t through its
/// unsigned type is allowed.
inline view<const std::uint32_t> unsigned_offsets(view<const std::int32_t> v) {
  return {reinterpret_cast<const std::uint32_t*>(v.data()), v.size()};
}

/// Cluster sizes, then per segment the largest cluster (ties: the smaller id) and the drop rule:
/// dropped when the kept cluster has <= min_keep_fraction * (segment points), so a segment
/// without clusters is always dropped. Nothing is read back.
template <class P, class M = memory_space_t<P>>
void dbscan_summarise(const P& policy, view<const std::int32_t> labels,
                      view<const std::uint32_t> seg, view<const std::uint32_t> offsets,
                      view<const std::int32_t> cluster_offset, double min_keep_fraction,
                      dbscan_summary_views out) {
  const std::size_t n_seg = out.kept_cluster.size();
  fill(policy, out.cluster_points, std::int32_t{0});
  for_each_index(policy, labels.size(),
                 count_cluster_point{labels, cluster_offset, seg, out.cluster_points});
  buffer<std::uint64_t, M> best(policy, n_seg);
  reduce_segments(policy, unsigned_offsets(cluster_offset), cluster_key{out.cluster_points},
                  best.view(), std::uint64_t{0}, maximum{});
  for_each_index(
      policy, n_seg,
      write_segment_summary{cluster_offset, offsets, best.view(), min_keep_fraction, out});
}

}  // namespace disc::detail

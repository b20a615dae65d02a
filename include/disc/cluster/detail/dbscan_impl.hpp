// The passes of disc::dbscan over the sorted grid: core flags, unions of core neighbours,
// component numbering, border assignment and the per-segment summary.
#pragma once

#include <disc/cluster/detail/grid.hpp>
#include <disc/cluster/detail/union_find.hpp>
#include <disc/core/detail/csr.hpp>

#include <cstdint>
#include <limits>

namespace disc::detail {

/// core[order[j]] = sorted_core[j] = 1 when sorted point j has at least min_points points within
/// eps (itself included). Counting stops at min_points. The sorted copy keeps the neighbour loops
/// below reading flags in the order they visit points.
template <class P>
void dbscan_core_flags(const P& policy, grid_ref g, double eps2, std::uint32_t min_points,
                       view<std::uint8_t> core, view<std::uint8_t> sorted_core) {
  for_each_index(policy, g.points.size(), [=] DISC_HD(std::size_t j) {
    const vec3f p = g.points[j];
    std::uint32_t count = 0;
    for (int c = 0; c < 9 && count < min_points; ++c) {
      std::uint32_t b = 0, e = 0;
      g.column(j, c, b, e);
      for (std::uint32_t k = b; k < e && count < min_points; ++k) {
        count += within_eps(p, g.points[k], eps2) ? 1u : 0u;
      }
    }
    const std::uint8_t is_core = count >= min_points ? 1 : 0;
    core[g.order[j]] = is_core;
    sorted_core[j] = is_core;
  });
}

/// Unites every pair of core points within eps; afterwards parent[i] is the smallest input index
/// of core point i's component (non-core: parent[i] = i). Each pair is visited from one side only:
/// columns 0-3 are the (dx, dy) < (0, 0) half of the 3 x 3, and column 4 (dx = dy = 0) holds the
/// z-1, z, z+1 cells in sorted order, whose points before j are the other half.
template <class P>
void dbscan_unite_cores(const P& policy, grid_ref g, double eps2,
                        view<const std::uint8_t> sorted_core, view<std::uint32_t> parent) {
  sequence(policy, parent, std::uint32_t{0});
  for_each_index(policy, g.points.size(), [=] DISC_HD(std::size_t j) {
    if (!sorted_core[j]) return;
    const std::uint32_t i = g.order[j];
    const vec3f p = g.points[j];
    for (int c = 0; c < 5; ++c) {
      std::uint32_t b = 0, e = 0;
      g.column(j, c, b, e);
      if (c == 4) e = static_cast<std::uint32_t>(j);
      for (std::uint32_t k = b; k < e; ++k) {
        if (!sorted_core[k] || !within_eps(p, g.points[k], eps2)) continue;
        // Equal parents are a common ancestor: the pair is already in one set, no finds needed.
        const std::uint32_t o = g.order[k];
        if (atomic_load(parent[i]) != atomic_load(parent[o])) uf_unite(parent, i, o);
      }
    }
  });
  uf_flatten(policy, parent);  // non-core points are their own roots
}

/// Numbers components per segment in order of their smallest point index: rank[i] (size n + 1)
/// counts the component heads before i; cluster_offset[s] = rank[offsets[s]]. Labels core points.
template <class P>
void dbscan_number(const P& policy, view<const std::uint32_t> parent, view<const std::uint8_t> core,
                   view<const std::uint32_t> seg, view<const std::uint32_t> offsets,
                   view<std::uint32_t> rank, view<std::int32_t> cluster_offset,
                   view<std::int32_t> labels) {
  const std::size_t n = parent.size();
  for_each_index(policy, n + 1, [=] DISC_HD(std::size_t i) {
    rank[i] = (i < n && core[i] && parent[i] == i) ? 1u : 0u;
  });
  exclusive_scan(policy, rank, rank, std::uint32_t{0});
  for_each_index(policy, offsets.size(), [=] DISC_HD(std::size_t s) {
    cluster_offset[s] = static_cast<std::int32_t>(rank[offsets[s]]);
  });
  for_each_index(policy, n, [=] DISC_HD(std::size_t i) {
    labels[i] = core[i] ? static_cast<std::int32_t>(rank[parent[i]]) - cluster_offset[seg[i]] : -1;
  });
}

/// A border point takes the smallest cluster id among the core points within eps of it.
template <class P>
void dbscan_borders(const P& policy, grid_ref g, double eps2, view<const std::uint8_t> sorted_core,
                    view<std::int32_t> labels) {
  for_each_index(policy, g.points.size(), [=] DISC_HD(std::size_t j) {
    if (sorted_core[j]) return;
    const std::uint32_t i = g.order[j];
    const vec3f p = g.points[j];
    std::int32_t best = std::numeric_limits<std::int32_t>::max();
    for (int c = 0; c < 9; ++c) {
      std::uint32_t b = 0, e = 0;
      g.column(j, c, b, e);
      for (std::uint32_t k = b; k < e; ++k) {
        if (!sorted_core[k]) continue;
        const std::int32_t l = labels[g.order[k]];
        if (l < best && within_eps(p, g.points[k], eps2)) best = l;
      }
    }
    labels[i] = best == std::numeric_limits<std::int32_t>::max() ? -1 : best;
  });
}

/// The per-segment summary outputs (see dbscan_result).
struct dbscan_summary_views {
  view<std::int32_t> cluster_count, kept_cluster, kept_points, cluster_points;
  view<std::uint8_t> dropped;
};

/// Cluster sizes, then per segment the largest cluster (ties: the smaller id) and the drop rule:
/// dropped when the kept cluster has <= min_keep_fraction * (segment points), so a segment
/// without clusters is always dropped.
template <class P, class M = memory_space_t<P>>
void dbscan_summarise(const P& policy, view<const std::int32_t> labels,
                      view<const std::uint32_t> seg, view<const std::uint32_t> offsets,
                      view<const std::int32_t> cluster_offset, std::size_t total,
                      double min_keep_fraction, dbscan_summary_views out) {
  const std::size_t n_seg = out.kept_cluster.size();
  fill(policy, out.cluster_points, std::int32_t{0});
  fill(policy, out.kept_cluster, std::int32_t{-1});
  fill(policy, out.kept_points, std::int32_t{0});
  auto sizes = out.cluster_points;
  for_each_index(policy, labels.size(), [=] DISC_HD(std::size_t i) {
    if (labels[i] >= 0) atomic_fetch_add(sizes[cluster_offset[seg[i]] + labels[i]], 1);
  });
  buffer<std::uint32_t, M> cluster_seg(policy, total);
  buffer<std::uint64_t, M> packed(policy, total);
  auto cs = cluster_seg.view();
  auto pk = packed.view();
  for_each_index(policy, total, [=] DISC_HD(std::size_t c) {
    const std::uint32_t s = segment_of(cluster_offset, static_cast<std::int64_t>(c));
    cs[c] = s;
    const auto local = static_cast<std::uint32_t>(c - cluster_offset[s]);
    pk[c] = (std::uint64_t(sizes[c]) << 32) | (0xFFFFFFFFu - local);
  });
  buffer<std::uint32_t, M> run_seg(policy, total);
  buffer<std::uint64_t, M> run_best(policy, total);
  const std::size_t runs = reduce_by_key(policy, cluster_seg, packed, run_seg, run_best, maximum{});
  auto rs = run_seg.view();
  auto rb = run_best.view();
  for_each_index(policy, runs, [=] DISC_HD(std::size_t r) {
    out.kept_cluster[rs[r]] = static_cast<std::int32_t>(0xFFFFFFFFu - std::uint32_t(rb[r]));
    out.kept_points[rs[r]] = static_cast<std::int32_t>(rb[r] >> 32);
  });
  for_each_index(policy, n_seg, [=] DISC_HD(std::size_t s) {
    out.cluster_count[s] = cluster_offset[s + 1] - cluster_offset[s];
    const double points = double(offsets[s + 1] - offsets[s]);
    out.dropped[s] =
        out.kept_cluster[s] < 0 || double(out.kept_points[s]) <= min_keep_fraction * points;
  });
}

}  // namespace disc::detail

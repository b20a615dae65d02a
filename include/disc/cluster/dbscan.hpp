// disc::dbscan: exact DBSCAN of point clouds, many segments per call, on both backends.
#pragma once

#include <disc/cluster/detail/dbscan_impl.hpp>
#include <disc/core/detail/accessible.hpp>

#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace disc {

/// Options of disc::dbscan.
struct dbscan_options {
  /// BBQ's rule (BBQ uses 0.9; 0, the default, turns it off): a segment is dropped when its
  /// largest cluster holds <= min_keep_fraction of the segment's points. In [0, 1].
  double min_keep_fraction = 0;
};

/// The result of disc::dbscan. Buffers are in the policy's memory space. Cluster ids are per
/// segment: 0, 1, 2, ... in order of each cluster's smallest core point index; the global id of
/// cluster c of segment s is cluster_offset[s] + c.
template <memory_space M>
struct dbscan_result {
  buffer<std::int32_t, M> labels;          ///< per point: cluster id in its segment, -1 noise
  buffer<std::uint8_t, M> core;            ///< per point: 1 for core points
  buffer<std::int32_t, M> cluster_count;   ///< per segment: number of clusters
  buffer<std::int32_t, M> cluster_offset;  ///< per segment + 1: global id of its cluster 0
  buffer<std::int32_t, M> kept_cluster;    ///< per segment: largest cluster, -1 without any
  buffer<std::int32_t, M> kept_points;     ///< per segment: points of the kept cluster
  buffer<std::uint8_t, M> dropped;         ///< per segment: 1 when dropped (see options)
  buffer<std::int32_t, M> cluster_points;  ///< per global cluster id: points (core + border)
  std::size_t total_clusters = 0;          ///< clusters of all segments

  [[nodiscard]] std::size_t segments() const noexcept { return cluster_count.size(); }
};

namespace detail {

/// Checks the scalar arguments for n points.
inline void check_dbscan_args(std::size_t n, float eps, int min_points,
                              const dbscan_options& options, const char* where) {
  require(std::isfinite(eps) && eps > 0, where,
          "eps must be positive and finite, got " + std::to_string(eps));
  require(min_points >= 1, where, "min_points must be >= 1, got " + std::to_string(min_points));
  require(options.min_keep_fraction >= 0 && options.min_keep_fraction <= 1, where,
          "min_keep_fraction must lie in [0, 1], got " + std::to_string(options.min_keep_fraction));
  require(n < std::size_t(std::numeric_limits<std::int32_t>::max()), where,
          "at most 2^31 - 2 points per call");
}

/// Checks the scalar arguments and the points' census (one wait for the device).
template <class P>
dbscan_census checked_census(const P& policy, view<const vec3f> points, float eps, int min_points,
                             const dbscan_options& options, const char* where) {
  check_dbscan_args(points.size(), eps, min_points, options, where);
  dbscan_census c = census_cells(policy, points, dbscan_cell_side(eps));
  require(c.first_non_finite == ~std::uint64_t(0), where,
          "point " + std::to_string(c.first_non_finite) + " is not finite");
  require(c.first_out_of_range == ~std::uint64_t(0), where,
          "point " + std::to_string(c.first_out_of_range)
              + " lies outside the grid's key range (coordinates / eps beyond [-2^20, 2^20 - 1])");
  return c;
}

/// Core flags, labels and cluster offsets of r for n > 0 points (segment ids `seg`).
template <class P, class M>
void dbscan_label(const P& policy, view<const vec3f> points, view<const std::uint32_t> seg,
                  view<const std::uint32_t> offsets, const dbscan_census& census, float eps,
                  std::uint32_t min_points, dbscan_result<M>& r) {
  const std::size_t n = points.size();
  const double eps2 = double(eps) * double(eps);
  auto grid = build_grid(policy, points, seg, offsets.size() - 1, census, dbscan_cell_side(eps));
  buffer<std::uint8_t, M> sorted_core(policy, n);
  dbscan_core_flags(policy, grid.ref(), eps2, min_points, r.core.view(), sorted_core.view());
  buffer<std::uint32_t, M> parent(policy, n);
  dbscan_unite_cores(policy, grid.ref(), eps2, sorted_core, offsets, parent.view());
  buffer<std::uint32_t, M> rank(policy, n + 1);
  dbscan_number(policy, parent, r.core, seg, offsets, rank.view(), r.cluster_offset.view(),
                r.labels.view());
  dbscan_borders(policy, grid.ref(), eps2, sorted_core, r.labels.view());
}

}  // namespace detail

namespace detail {
/// dbscan of the segments of valid CSR `offsets` (in the policy's memory) with checked arguments
/// and a census whose cell bounds hold every point's cell (wider bounds give the same result).
/// With count_clusters false nothing is read back: total_clusters stays 0 and cluster_points
/// holds a count for each of the first (unread) total clusters of its n entries, for a caller
/// that needs only the labels and the per-segment summary.
template <class P>
dbscan_result<memory_space_t<P>> dbscan_with_census(const P& policy, view<const vec3f> points,
                                                    view<const std::uint32_t> offsets,
                                                    const dbscan_census& census, float eps,
                                                    int min_points, const dbscan_options& options,
                                                    bool count_clusters) {
  using M = memory_space_t<P>;
  const std::size_t n = points.size(), n_seg = offsets.size() - 1;
  dbscan_result<M> r{buffer<std::int32_t, M>(policy, n),
                     buffer<std::uint8_t, M>(policy, n),
                     buffer<std::int32_t, M>(policy, n_seg),
                     buffer<std::int32_t, M>(policy, n_seg + 1),
                     buffer<std::int32_t, M>(policy, n_seg),
                     buffer<std::int32_t, M>(policy, n_seg),
                     buffer<std::uint8_t, M>(policy, n_seg),
                     {},
                     0};
  buffer<std::uint32_t, M> seg(policy, n);
  expand_segments(policy, offsets, seg.view());
  auto sv = seg.view();
  if (n > 0) {
    dbscan_label(policy, points, view<const std::uint32_t>(sv), offsets, census, eps,
                 static_cast<std::uint32_t>(min_points), r);
  } else {
    fill(policy, r.cluster_offset, std::int32_t{0});
  }
  if (count_clusters) {
    r.total_clusters = static_cast<std::size_t>(
        std::get<0>(read_each(policy, r.cluster_offset.view().subview(n_seg, 1))));
  }
  // Every cluster has a core point: n entries hold them all.
  r.cluster_points = buffer<std::int32_t, M>(policy, count_clusters ? r.total_clusters : n);
  dbscan_summarise(policy, r.labels, seg, offsets, r.cluster_offset, options.min_keep_fraction,
                   {r.cluster_count.view(), r.kept_cluster.view(), r.kept_points.view(),
                    r.cluster_points.view(), r.dropped.view()});
  return r;
}

/// dbscan of the segments of valid CSR `offsets` (in the policy's memory): the body of both
/// overloads, after their offset checks.
template <class P>
dbscan_result<memory_space_t<P>> dbscan_segments(const P& policy, view<const vec3f> points,
                                                 view<const std::uint32_t> offsets, float eps,
                                                 int min_points, const dbscan_options& options,
                                                 const char* where) {
  const dbscan_census census = checked_census(policy, points, eps, min_points, options, where);
  return dbscan_with_census(policy, points, offsets, census, eps, min_points, options, true);
}
}  // namespace detail

/// Exact DBSCAN of every segment of `points` in one call: segment s is
/// points[segment_offsets[s], segment_offsets[s + 1]) (CSR: n_segments + 1 nondecreasing integer
/// offsets from 0 to points.size(), in the policy's memory space); points of different segments
/// never connect. A point's neighbours are the points of its segment within distance <= eps,
/// itself included; it is core with >= min_points neighbours. Clusters are the connected
/// components of core points; a border point joins the neighbouring core cluster with the
/// smallest id; the rest is noise (-1). Results are identical on both backends.
/// Throws disc::error for eps not positive and finite, min_points < 1, bad offsets, a
/// min_keep_fraction outside [0, 1], a non-finite point or one whose cell lies outside the
/// grid's key range (both named by index), or 2^31 - 1 points or more.
template <execution_policy P, viewable Points, viewable Offsets>
requires std::integral<std::remove_const_t<element_t<Offsets>>> dbscan_result<memory_space_t<P>>
dbscan(const P& policy, Points&& points_arg, Offsets&& offsets_arg, float eps, int min_points,
       dbscan_options options = {}) {
  constexpr const char* where = "disc::dbscan";
  view<const vec3f> points = as_view(points_arg);
  auto offsets_in = as_view(offsets_arg);
  detail::require_accessible(policy, points, where, "points");
  detail::require_accessible(policy, offsets_in, where, "segment_offsets");
  const auto offsets =
      to_buffer(policy, detail::checked_offsets(policy, offsets_in, points.size(), where));
  return detail::dbscan_segments(policy, points, offsets.view(), eps, min_points, options, where);
}

/// dbscan of segments whose offsets the caller guarantees (CSR from 0 to points.size(), as
/// voxelize_segments writes them): no copy of the offsets to the host and back (see
/// disc::unchecked_t). The points are still checked, since the grid needs their census.
template <execution_policy P>
dbscan_result<memory_space_t<P>> dbscan(const P& policy, unchecked_t, view<const vec3f> points,
                                        view<const std::uint32_t> offsets, float eps,
                                        int min_points, dbscan_options options = {}) {
  constexpr const char* where = "disc::dbscan";
  require(!offsets.empty(), where, "segment offsets need n_segments + 1 entries, got none");
  detail::require_accessible(policy, points, where, "points");
  detail::require_accessible(policy, offsets, where, "segment_offsets");
  return detail::dbscan_segments(policy, points, offsets, eps, min_points, options, where);
}

/// Exact DBSCAN of one cloud: dbscan with a single segment holding every point.
template <execution_policy P, viewable Points>
dbscan_result<memory_space_t<P>> dbscan(const P& policy, Points&& points_arg, float eps,
                                        int min_points, dbscan_options options = {}) {
  view<const vec3f> points = as_view(points_arg);
  detail::require_accessible(policy, points, "disc::dbscan", "points");
  const std::vector<std::uint32_t> offsets{0, static_cast<std::uint32_t>(points.size())};
  return dbscan(policy, points, to_buffer(policy, offsets), eps, min_points, options);
}

}  // namespace disc

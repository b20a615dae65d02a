// The per-frame geometry front end composed from its stages: mask statistics and filters,
// per-segment back-projection, per-segment voxels with normals and viewing directions, and
// batched DBSCAN of the voxel centroids keeping each segment's largest cluster. Every stage is
// also usable alone.
//
// DBSCAN runs on the voxel centroids, not the raw points, as ConceptGraphs denoises its
// voxel-downsampled clouds: a 1200x680 frame has ~15x fewer voxels than points, and a point's
// eps-ball holds hundreds of raw points but tens of voxels.
#pragma once

#include <disc/cluster/dbscan.hpp>
#include <disc/core/detail/csr.hpp>
#include <disc/core/functional.hpp>
#include <disc/core/fused.hpp>
#include <disc/geometry/backproject.hpp>
#include <disc/geometry/mask_filter.hpp>
#include <disc/geometry/normals.hpp>
#include <disc/geometry/segment_voxels.hpp>

#include <cmath>
#include <cstdint>
#include <string>

namespace disc {

/// Thresholds of the front end; defaults are ConceptGraphs' and BBQ's
/// (../shared/notes/peer-protocols.md, docs/api/map.md).
struct frontend_config {
  mask_filter_config filter{};     ///< mask filters
  int stride = 1;                  ///< back-project every stride-th column and row
  bool denoise = true;             ///< DBSCAN per segment, keep its largest cluster
  float dbscan_eps = 0.1f;         ///< metres, between voxel centroids (ConceptGraphs' run)
  int dbscan_min_points = 10;      ///< voxels, including the voxel itself
  double min_keep_fraction = 0.0;  ///< BBQ's 0.9 rule; 0 = off
  float voxel_size = 0.025f;       ///< metres
};

namespace detail {
/// 1 when CSR segment s is empty.
struct is_empty_segment {
  view<const std::uint32_t> offsets;
  DISC_HD std::size_t operator()(std::size_t s) const {
    return offsets[s] == offsets[s + 1] ? 1 : 0;
  }
};
}  // namespace detail

/// What the front end made of one frame, in the policy's memory space.
template <memory_space M>
struct frontend_result {
  mask_filter_result<M> filtered;  ///< per mask: statistics, verdicts, segment
  segment_points<M> points;        ///< per segment: back-projected points
  segment_voxels<M> voxels;        ///< per segment: the voxels of its largest cluster
  std::size_t noise_voxels = 0;    ///< voxels outside their segment's kept cluster
  /// Bounds of the frame's voxel coordinates (its points' voxels; every segment voxel lies in
  /// them), empty (hi < lo) without points.
  vec3<std::int32_t> voxel_lo{0, 0, 0}, voxel_hi{-1, -1, -1};

  /// Segments left without voxels, counted when asked (a read back; the mapper never asks).
  template <policy_for<M> P>
  [[nodiscard]] std::size_t dropped_segments(const P& policy) const {
    return transform_reduce(policy, voxels.segment_count,
                            detail::is_empty_segment{voxels.offsets.view()}, std::size_t{0},
                            plus{});
  }
};

namespace detail {

/// keep[i] = 1 when voxel i lies in its segment's kept cluster, the segment not dropped.
struct is_in_kept_cluster {
  view<const std::uint32_t> offsets;
  view<const std::int32_t> labels;
  view<const std::int32_t> kept;
  view<const std::uint8_t> dropped;
  view<std::uint8_t> keep;
  DISC_HD void operator()(std::size_t i) const {
    const std::uint32_t s = segment_of(offsets, static_cast<std::int64_t>(i));
    keep[i] = dropped[s] == 0 && kept[s] >= 0 && labels[i] == kept[s] ? 1 : 0;
  }
};

/// keep[i] = 1 when voxel i lies in its segment's kept cluster (segments are CSR `offsets`).
template <class P, class M>
void largest_cluster_flags(const P& policy, const dbscan_result<M>& r,
                           view<const std::uint32_t> offsets, view<std::uint8_t> keep) {
  for_each_index(
      policy, keep.size(),
      is_in_kept_cluster{offsets, r.labels.view(), r.kept_cluster.view(), r.dropped.view(), keep});
}

/// The voxels of `v` whose keep flag is 1, with offsets recomputed; returns how many went.
template <class P, class M>
std::size_t compact_segment_voxels(const P& policy, segment_voxels<M>& v,
                                   view<const std::uint8_t> keep) {
  const std::size_t n = v.size();
  buffer<std::uint32_t, M> ids(policy, n);
  const std::size_t m = select_indices(policy, n, ids, is_nonzero_at<std::uint8_t>{keep});
  ids.resize(policy, m);
  buffer<std::uint32_t, M> seg(policy, n), kept_seg(policy, m);
  expand_segments(policy, v.offsets.view(), seg.view());
  auto picked = [&](const auto& b) {
    using T = typename std::remove_cvref_t<decltype(b)>::value_type;
    return buffer<T, M>(policy, m);
  };
  auto keys = picked(v.keys);
  auto counts = picked(v.counts);
  auto centroids = picked(v.centroids);
  auto normals = picked(v.normals);
  auto view_dirs = picked(v.view_dirs);
  for_each_indices(policy, gather_loop(ids, seg, kept_seg), gather_loop(ids, v.keys, keys),
                   gather_loop(ids, v.counts, counts), gather_loop(ids, v.centroids, centroids),
                   gather_loop(ids, v.normals, normals), gather_loop(ids, v.view_dirs, view_dirs));
  v.keys = std::move(keys);
  v.counts = std::move(counts);
  v.centroids = std::move(centroids);
  v.normals = std::move(normals);
  v.view_dirs = std::move(view_dirs);
  offsets_of_sorted(policy, kept_seg.view(), v.offsets.view());
  return n - m;
}

/// What one reduction over a frame's segment elements tells the front end: the depth counts that
/// size the back-projection and the census of the points' voxels that voxelization sorts by, so
/// the two stages need no reads of their own.
struct frame_point_census {
  depth_counts depth;
  point_census voxels;
  DISC_HD friend frame_point_census operator+(const frame_point_census& a,
                                              const frame_point_census& b) {
    return {a.depth + b.depth, a.voxels + b.voxels};
  }
};

/// Element e's share of the census: its depth verdict and, with valid depth, its point's voxel
/// (the point backproject_segments computes for it; an out-of-range one is named by element).
struct element_point_census {
  segment_element el;
  depth_view depth;
  pinhole_camera cam;
  rigid_transform pose;
  float voxel_size;
  DISC_HD frame_point_census operator()(std::size_t e) const {
    std::size_t p = 0;
    if (el.segment(e, p) == segment_element::none) return {};
    if (!(depth.at(p) > 0.0f)) return {{0, 1}, {}};
    const vec3f x = pixel_point(cam, pose, depth, static_cast<std::size_t>(cam.width), p);
    return {{1, 0}, census_of(x, voxel_size, e)};
  }
};

/// DBSCAN cell bounds for the centroids of voxels with coordinates in [lo, hi]: a centroid lies
/// in its voxel's cube, so the bounds of the cubes grown by a voxel hold every centroid's cell
/// (wider bounds than the cells' own give DBSCAN the same result). False when they leave the
/// grid's key range, where the centroids' own census decides.
inline bool centroid_cells(const vec3<std::int32_t>& lo, const vec3<std::int32_t>& hi,
                           float voxel_size, double side, dbscan_census& out) {
  const double v = voxel_size;
  const auto cell = [&](std::int64_t k) {
    return std::floor(double(k) * v / side);
  };
  const double l[3] = {cell(std::int64_t{lo.x} - 1), cell(std::int64_t{lo.y} - 1),
                       cell(std::int64_t{lo.z} - 1)};
  const double h[3] = {cell(std::int64_t{hi.x} + 2), cell(std::int64_t{hi.y} + 2),
                       cell(std::int64_t{hi.z} + 2)};
  for (int a = 0; a < 3; ++a)
    if (!(l[a] >= voxel_key::min_coordinate && h[a] <= voxel_key::max_coordinate)) return false;
  out = dbscan_census{};
  out.lo = {std::int64_t(l[0]), std::int64_t(l[1]), std::int64_t(l[2])};
  out.hi = {std::int64_t(h[0]), std::int64_t(h[1]), std::int64_t(h[2])};
  return true;
}

/// normals[i] = the depth-image normal at point i's pixel (pixels: v * width + u), world frame.
struct point_normal_of {
  pinhole_camera cam;
  depth_view depth;
  rigid_transform pose;
  view<const std::uint32_t> pixels;
  std::size_t width;
  view<vec3f> normals;
  DISC_HD void operator()(std::size_t i) const {
    normals[i] = pixel_normal(cam, depth, pose, static_cast<int>(pixels[i] % width),
                              static_cast<int>(pixels[i] / width));
  }
};

/// The depth-image normal at every point's pixel, in the world frame.
template <class P, class M>
buffer<vec3f, M> point_normals(const P& policy, const pinhole_camera& cam, const depth_view& depth,
                               const rigid_transform& pose, const segment_points<M>& pts) {
  buffer<vec3f, M> out(policy, pts.size());
  for_each_index(policy, pts.size(),
                 point_normal_of{cam, depth, pose, pts.pixel.view(),
                                 static_cast<std::size_t>(cam.width), out.view()});
  return out;
}

}  // namespace detail

namespace detail {

/// filter_masks and the census of the frame's segment points, with as few reads as the masks
/// allow: a label image's elements are its pixels, so the census runs before the filter's counts
/// are read and comes back with them; a binary stack's elements depend on the kept masks.
template <execution_policy P>
frame_point_census filter_and_count(const P& policy, const pinhole_camera& camera,
                                    const depth_view& depth, const rigid_transform& pose,
                                    const frame_masks& masks, const frontend_config& config,
                                    mask_filter_result<memory_space_t<P>>& filtered,
                                    const char* where) {
  using M = memory_space_t<P>;
  buffer<std::uint32_t, M> counts(policy, 2);
  filtered = filter_masks_unread(policy, camera, depth, masks, config.filter, counts.view(), where);
  buffer<frame_point_census, M> census(policy, 1);
  const auto count_points = [&](std::uint32_t segments) {
    const segment_element el{masks, filtered.segment_of_mask.view(), filtered.kept.view(),
                             config.stride};
    transform_reduce_into(policy, element_count(camera, el, segments),
                          element_point_census{el, depth, camera, pose, config.voxel_size},
                          frame_point_census{}, plus{}, census.view());
  };
  const auto bad = counts.view().subview(0, 1), kept = counts.view().subview(1, 1);
  if (masks.is_label_image()) {
    count_points(0);
    const auto [b, k, c] = read_each(policy, bad, kept, census.view());
    finish_filter(policy, filtered, b, k, masks, where);
    return c;
  }
  const auto [b, k] = read_each(policy, bad, kept);
  finish_filter(policy, filtered, b, k, masks, where);
  count_points(k);
  return std::get<0>(read_each(policy, census.view()));
}

/// The voxels of the segments' largest DBSCAN clusters, in place; the cell bounds come from the
/// voxels' census where they can, and the cluster total is never read.
template <execution_policy P>
void denoise_voxels(const P& policy, const frontend_config& config, const point_census& voxels,
                    frontend_result<memory_space_t<P>>& r) {
  constexpr const char* where = "disc::dbscan";
  const view<const vec3f> centroids = r.voxels.centroids.view();
  const dbscan_options options{config.min_keep_fraction};
  check_dbscan_args(centroids.size(), config.dbscan_eps, config.dbscan_min_points, options, where);
  dbscan_census cells;
  if (!centroid_cells(voxels.lo, voxels.hi, config.voxel_size, dbscan_cell_side(config.dbscan_eps),
                      cells))
    cells = checked_census(policy, centroids, config.dbscan_eps, config.dbscan_min_points, options,
                           where);
  const auto db = dbscan_with_census(policy, centroids, r.voxels.offsets.view(), cells,
                                     config.dbscan_eps, config.dbscan_min_points, options, false);
  buffer<std::uint8_t, memory_space_t<P>> keep(policy, r.voxels.size());
  largest_cluster_flags(policy, db, r.voxels.offsets.view(), keep.view());
  r.noise_voxels = compact_segment_voxels(policy, r.voxels, keep.view());
}

}  // namespace detail

/// Runs the front end on one frame: filter_masks, backproject_segments, voxelize_segments with
/// depth-image normals and viewing directions from the camera centre, then (when
/// config.denoise) dbscan of every segment's voxel centroids, keeping the voxels of each
/// segment's largest cluster. The stages' own reads are pooled: one census of the segment
/// points sizes back-projection and voxelization and comes back with the filter's counts, and
/// DBSCAN takes its grid's bounds from the voxels. Throws disc::error as its stages do
/// (invalid camera, pose, sizes, thresholds, a point outside the voxel key range, named by its
/// pixel) before any work.
template <execution_policy P>
frontend_result<memory_space_t<P>> run_frontend(const P& policy, const pinhole_camera& camera,
                                                const depth_view& depth,
                                                const Eigen::Matrix4f& camera_to_world,
                                                const frame_masks& masks,
                                                const frontend_config& config = {}) {
  using M = memory_space_t<P>;
  constexpr const char* where = "disc::run_frontend";
  const rigid_transform pose = to_rigid_transform(camera_to_world, where);
  validate(camera, where);
  require(std::isfinite(config.voxel_size) && config.voxel_size > 0, where,
          "voxel size must be positive and finite, got " + std::to_string(config.voxel_size));
  require(config.stride >= 1, where,
          "stride must be at least 1, got " + std::to_string(config.stride));
  require(camera.pixel_count() < 0xffffffffu, where, "at most 2^32 - 2 pixels");
  frontend_result<M> r;
  const detail::frame_point_census c =
      detail::filter_and_count(policy, camera, depth, pose, masks, config, r.filtered, where);
  // The census names segment elements; a binary stack's are (mask, pixel) pairs.
  detail::require_in_key_range(c.voxels, where, "the point of pixel",
                               [&](std::uint64_t e) { return e % camera.pixel_count(); });
  if (c.voxels.ok > 0) {
    r.voxel_lo = c.voxels.lo;
    r.voxel_hi = c.voxels.hi;
  }
  const detail::segment_element el{masks, r.filtered.segment_of_mask.view(), r.filtered.kept.view(),
                                   config.stride};
  r.points =
      detail::backproject_counted(policy, camera, depth, pose, el, r.filtered.kept_count, c.depth);
  const auto normals = detail::point_normals(policy, camera, depth, pose, r.points);
  const segment_voxel_options vo{config.voxel_size};
  detail::check_voxelize_args(policy, r.points.points.view(), {}, normals.view(),
                              pose.translation(), vo, where);
  r.voxels = detail::voxelize_counted(policy, r.points.points.view(), r.points.offsets.view(), {},
                                      normals.view(), pose.translation(), vo, c.voxels);
  if (config.denoise && r.voxels.size() > 0) detail::denoise_voxels(policy, config, c.voxels, r);
  return r;
}

}  // namespace disc

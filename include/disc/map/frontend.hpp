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
#include <disc/core/functional.hpp>
#include <disc/core/fused.hpp>
#include <disc/geometry/backproject.hpp>
#include <disc/geometry/mask_filter.hpp>
#include <disc/geometry/normals.hpp>
#include <disc/geometry/segment_voxels.hpp>

#include <cstdint>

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
  buffer<std::uint32_t, M> queries(policy, std::size_t{v.segment_count} + 1);
  for_each_indices(policy, gather_loop(ids, seg, kept_seg), gather_loop(ids, v.keys, keys),
                   gather_loop(ids, v.counts, counts), gather_loop(ids, v.centroids, centroids),
                   gather_loop(ids, v.normals, normals), gather_loop(ids, v.view_dirs, view_dirs),
                   sequence_loop(queries, 0u));
  v.keys = std::move(keys);
  v.counts = std::move(counts);
  v.centroids = std::move(centroids);
  v.normals = std::move(normals);
  v.view_dirs = std::move(view_dirs);
  lower_bound(policy, kept_seg, queries, v.offsets);
  return n - m;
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

/// Runs the front end on one frame: filter_masks, backproject_segments, voxelize_segments with
/// depth-image normals and viewing directions from the camera centre, then (when
/// config.denoise) dbscan of every segment's voxel centroids, keeping the voxels of each
/// segment's largest cluster. Throws disc::error as its stages do (invalid
/// camera, pose, sizes, thresholds) before any work.
template <execution_policy P>
frontend_result<memory_space_t<P>> run_frontend(const P& policy, const pinhole_camera& camera,
                                                const depth_view& depth,
                                                const Eigen::Matrix4f& camera_to_world,
                                                const frame_masks& masks,
                                                const frontend_config& config = {}) {
  using M = memory_space_t<P>;
  constexpr const char* where = "disc::run_frontend";
  const rigid_transform pose = to_rigid_transform(camera_to_world, where);
  require(std::isfinite(config.voxel_size) && config.voxel_size > 0, where,
          "voxel size must be positive and finite, got " + std::to_string(config.voxel_size));
  frontend_result<M> r;
  r.filtered = filter_masks(policy, camera, depth, masks, config.filter);
  r.points = backproject_segments(policy, camera, depth, camera_to_world, masks, r.filtered,
                                  backproject_options{config.stride});
  const auto normals = detail::point_normals(policy, camera, depth, pose, r.points);
  // The offsets come from backproject_segments and voxelize_segments: valid CSR, so neither
  // stage copies them to the host to check them.
  r.voxels = voxelize_segments(policy, unchecked, r.points.points.view(), r.points.offsets.view(),
                               {}, normals.view(), pose.translation(),
                               segment_voxel_options{config.voxel_size});
  if (config.denoise && r.voxels.size() > 0) {
    const auto db = dbscan(policy, unchecked, r.voxels.centroids.view(), r.voxels.offsets.view(),
                           config.dbscan_eps, config.dbscan_min_points,
                           dbscan_options{config.min_keep_fraction});
    buffer<std::uint8_t, M> keep(policy, r.voxels.size());
    detail::largest_cluster_flags(policy, db, r.voxels.offsets.view(), keep.view());
    r.noise_voxels = detail::compact_segment_voxels(policy, r.voxels, keep.view());
  }
  return r;
}

}  // namespace disc

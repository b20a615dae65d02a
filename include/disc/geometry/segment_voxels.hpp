// Per-segment voxelization: every segment's sorted unique voxels with point count, centroid,
// normal and viewing direction, for all segments of a frame in one sort.
//
// Points are sorted by (segment, voxel). When the kept points' voxel bounds span fewer than
// 2^32 cells (any depth frame at a few-centimetre voxel size) the sort key is one 64-bit integer,
// segment above a frame-relative 32-bit voxel code; otherwise two stable radix sorts (full voxel
// key, then segment) give the same order.
#pragma once

#include <disc/core/detail/accessible.hpp>
#include <disc/core/detail/csr.hpp>
#include <disc/geometry/detail/segment_voxels_impl.hpp>

#include <cmath>
#include <concepts>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace disc {

/// The voxels of every segment as CSR: segment s owns voxels [offsets[s], offsets[s + 1]),
/// ascending by key. Buffers are in the policy's memory space.
template <memory_space M>
struct segment_voxels {
  buffer<std::uint32_t, M> offsets;    ///< segment_count + 1 values
  buffer<voxel_key, M> keys;           ///< per segment ascending
  buffer<std::uint32_t, M> counts;     ///< points per voxel
  buffer<vec3f, M> centroids;          ///< mean point per voxel
  buffer<vec3f, M> normals;            ///< normalised sum of the points' normals, or zero
  buffer<vec3f, M> view_dirs;          ///< normalised sum of unit camera-to-point directions
  std::uint32_t segment_count = 0;     ///< segments, including ones left without voxels
  std::size_t skipped_non_finite = 0;  ///< kept points with a NaN or infinite coordinate
  float voxel_size = 0;

  /// Number of voxels of all segments.
  [[nodiscard]] std::size_t size() const noexcept { return keys.size(); }
};

/// Options of voxelize_segments.
struct segment_voxel_options {
  float voxel_size = 0.025f;  ///< metres (ConceptGraphs' and BBQ's default)
};

namespace detail {
/// The checks of voxelize_segments that need no offsets.
template <class P>
void check_voxelize_args(const P& policy, view<const vec3f> points, view<const std::uint8_t> keep,
                         view<const vec3f> normals, vec3f camera_centre,
                         const segment_voxel_options& options, const char* where) {
  const std::size_t n = points.size();
  require(std::isfinite(options.voxel_size) && options.voxel_size > 0, where,
          "voxel size must be positive and finite, got " + std::to_string(options.voxel_size));
  require(
      keep.empty() || keep.size() == n, where,
      "keep has " + std::to_string(keep.size()) + " flags for " + std::to_string(n) + " points");
  require(normals.empty() || normals.size() == n, where,
          "normals has " + std::to_string(normals.size()) + " entries for " + std::to_string(n)
              + " points");
  require(is_finite(camera_centre), where, "camera centre is not finite");
  require(n < std::numeric_limits<std::uint32_t>::max(), where, "at most 2^32 - 2 points");
  require_accessible(policy, points, where, "points");
  require_accessible(policy, keep, where, "keep");
  require_accessible(policy, normals, where, "normals");
}

/// voxelize_segments of valid CSR `offsets` (in the policy's memory), after the checks, with the
/// census of the kept points known and none of them out of range: nothing waits but the run
/// count.
template <class P>
segment_voxels<memory_space_t<P>> voxelize_counted(const P& policy, view<const vec3f> points,
                                                   view<const std::uint32_t> offsets,
                                                   view<const std::uint8_t> keep,
                                                   view<const vec3f> normals, vec3f camera_centre,
                                                   const segment_voxel_options& options,
                                                   const point_census& c) {
  using M = memory_space_t<P>;
  buffer<std::uint32_t, M> seg(policy, points.size());
  expand_segments(policy, offsets, seg.view());
  const segment_point_source src{points, seg.view(), keep, normals, options.voxel_size};
  segment_voxels<M> out;
  out.segment_count = static_cast<std::uint32_t>(offsets.size() - 1);
  out.skipped_non_finite = c.non_finite;
  out.voxel_size = options.voxel_size;
  finish_segment_voxels(policy, src, sort_segment_points(policy, src, c, out.segment_count),
                        camera_centre, out);
  return out;
}

/// Throws unless the census found no point outside the voxel key range; the error names the
/// first as `what` and its index, mapped through `name` (the front end names a pixel).
template <class Name = std::identity>
void require_in_key_range(const point_census& c, const char* where, const char* what,
                          Name name = {}) {
  if (c.first_out_of_range == ~std::uint64_t(0)) return;
  throw error(where, std::string(what) + " " + std::to_string(name(c.first_out_of_range))
                         + " lies outside the voxel key range (coordinates / voxel size beyond "
                           "[-2^20, 2^20 - 1])");
}

/// voxelize_segments of valid CSR `offsets` (in the policy's memory), after the checks.
template <class P>
segment_voxels<memory_space_t<P>> voxelize_checked(const P& policy, view<const vec3f> points,
                                                   view<const std::uint32_t> offsets,
                                                   view<const std::uint8_t> keep,
                                                   view<const vec3f> normals, vec3f camera_centre,
                                                   const segment_voxel_options& options,
                                                   const char* where) {
  // The census reads only the points and flags; the segments are not needed for it.
  const segment_point_source src{points, {}, keep, normals, options.voxel_size};
  const point_census c = kept_census(policy, src);
  require_in_key_range(c, where, "point");
  return voxelize_counted(policy, points, offsets, keep, normals, camera_centre, options, c);
}

}  // namespace detail

/// The voxels of every segment of `points` (CSR: segment s is points[offsets[s], offsets[s + 1])),
/// skipping points whose `keep` flag is 0 (an empty `keep` keeps all; e.g. the points outside a
/// segment's largest DBSCAN cluster) and non-finite points (counted). Each voxel gets its point
/// count, centroid, the normalised sum of the points' `normals` (per point; empty gives zero
/// normals) and the normalised sum of the unit directions from `camera_centre` to its points.
/// Sums run in point order within a voxel. Throws disc::error for sizes that disagree, bad
/// offsets, a voxel size that is not positive and finite, a non-finite camera centre, 2^32 - 1
/// points or more, a kept point outside the voxel key range (named by index) or unreachable
/// memory.
template <execution_policy P, viewable Points, viewable Offsets>
requires std::integral<std::remove_const_t<element_t<Offsets>>> segment_voxels<memory_space_t<P>>
voxelize_segments(const P& policy, Points&& points_arg, Offsets&& offsets_arg,
                  view<const std::uint8_t> keep, view<const vec3f> normals, vec3f camera_centre,
                  segment_voxel_options options = {}) {
  constexpr const char* where = "disc::voxelize_segments";
  const view<const vec3f> points = as_view(points_arg);
  const auto offsets_in = as_view(offsets_arg);
  const std::size_t n = points.size();
  detail::check_voxelize_args(policy, points, keep, normals, camera_centre, options, where);
  require(!offsets_in.empty(), where, "segment offsets need n_segments + 1 entries, got none");
  detail::require_accessible(policy, offsets_in, where, "segment offsets");
  const auto offsets = to_buffer(policy, detail::checked_offsets(policy, offsets_in, n, where));
  return detail::voxelize_checked(policy, points, offsets.view(), keep, normals, camera_centre,
                                  options, where);
}

/// voxelize_segments of offsets the caller guarantees (CSR from 0 to points.size(), as
/// backproject_segments writes them): no copy of the offsets to the host and back (see
/// disc::unchecked_t). Every other check stays.
template <execution_policy P>
segment_voxels<memory_space_t<P>> voxelize_segments(const P& policy, unchecked_t,
                                                    view<const vec3f> points,
                                                    view<const std::uint32_t> offsets,
                                                    view<const std::uint8_t> keep,
                                                    view<const vec3f> normals, vec3f camera_centre,
                                                    segment_voxel_options options = {}) {
  constexpr const char* where = "disc::voxelize_segments";
  detail::check_voxelize_args(policy, points, keep, normals, camera_centre, options, where);
  require(!offsets.empty(), where, "segment offsets need n_segments + 1 entries, got none");
  detail::require_accessible(policy, offsets, where, "segment offsets");
  return detail::voxelize_checked(policy, points, offsets, keep, normals, camera_centre, options,
                                  where);
}

}  // namespace disc

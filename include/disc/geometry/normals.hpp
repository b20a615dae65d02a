// Surface normals: per pixel from the depth image (cross product of neighbour differences), and
// per voxel by summing the normals and viewing directions of the points that fall into it.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/numeric.hpp>
#include <disc/core/sort.hpp>
#include <disc/geometry/frame.hpp>

#include <cstdint>
#include <string>

namespace disc {

namespace detail {

/// Neighbours whose depth differs by more than this fraction of the pixel's depth lie across a
/// depth discontinuity (another surface) and are not used for its normal; surfaces seen at up
/// to about 80 degrees from the viewing ray stay below it at one-pixel spacing.
inline constexpr float normal_depth_jump = 0.1f;

/// The unit normal at pixel (u, v), oriented towards the camera, rotated by `pose`; zero when
/// the pixel's depth is invalid or no horizontal or no vertical neighbour has valid depth on the
/// same surface (see normal_depth_jump).
DISC_HD inline vec3f pixel_normal(const pinhole_camera& cam, const depth_view& depth,
                                  const rigid_transform& pose, int u, int v) {
  const vec3f zero{0, 0, 0};
  const float z = depth.at(u, v);
  if (z <= 0.0f) return zero;
  const vec3f p = cam.unproject(static_cast<float>(u), static_cast<float>(v), z);
  auto at = [&](int uu, int vv, vec3f& out) {
    if (uu < 0 || vv < 0 || uu >= cam.width || vv >= cam.height) return false;
    const float zz = depth.at(uu, vv);
    if (zz <= 0.0f || std::abs(zz - z) > normal_depth_jump * z) return false;
    out = cam.unproject(static_cast<float>(uu), static_cast<float>(vv), zz);
    return true;
  };
  vec3f q{}, dx{}, dy{};
  if (at(u + 1, v, q)) {
    dx = q - p;
  } else if (at(u - 1, v, q)) {
    dx = p - q;
  } else {
    return zero;
  }
  if (at(u, v + 1, q)) {
    dy = q - p;
  } else if (at(u, v - 1, q)) {
    dy = p - q;
  } else {
    return zero;
  }
  vec3f n = cross(dx, dy);
  const float len = norm(n);
  if (!(len > 0.0f) || !std::isfinite(len)) return zero;
  n = n * (1.0f / len);
  if (dot(n, p) > 0.0f) n = n * -1.0f;  // towards the camera: dot(n, ray) < 0
  return pose.rotate(n);
}

/// A point's contribution to its voxel: normal, unit viewing direction and a count.
struct voxel_normal_sum {
  vec3f normal{};
  vec3f view_dir{};
  std::uint32_t count = 0;
  DISC_HD friend voxel_normal_sum operator+(const voxel_normal_sum& a, const voxel_normal_sum& b) {
    return {a.normal + b.normal, a.view_dir + b.view_dir, a.count + b.count};
  }
};

DISC_HD inline vec3f normalized_or_zero(vec3f a) {
  const float len = norm(a);
  return len > 0.0f && std::isfinite(len) ? a * (1.0f / len) : vec3f{0, 0, 0};
}

/// Writes n[i] = the normal of pixel i (row-major, w columns).
struct write_pixel_normal {
  pinhole_camera cam;
  depth_view depth;
  rigid_transform pose;
  std::size_t w;
  view<vec3f> n;
  DISC_HD void operator()(std::size_t i) const {
    n[i] = pixel_normal(cam, depth, pose, static_cast<int>(i % w), static_cast<int>(i / w));
  }
};

template <execution_policy P>
buffer<vec3f, memory_space_t<P>> normals_unchecked(const P& policy, const pinhole_camera& cam,
                                                   const depth_view& depth,
                                                   const rigid_transform& pose) {
  buffer<vec3f, memory_space_t<P>> out(policy, cam.pixel_count());
  for_each_index(
      policy, cam.pixel_count(),
      write_pixel_normal{cam, depth, pose, static_cast<std::size_t>(cam.width), out.view()});
  return out;
}

}  // namespace detail

/// The unit normal of every pixel (row-major) in the camera frame, oriented towards the camera
/// (dot(n, ray) < 0): normalised cross(right - p, lower - p) of the back-projected neighbours,
/// falling back to p - left and p - upper at borders, invalid neighbours and depth jumps
/// (detail::normal_depth_jump); (0, 0, 0) where the pixel or both neighbours of a direction lack
/// valid depth on the same surface. Throws disc::error for an invalid
/// camera, a depth image of another size or unreachable memory.
template <execution_policy P>
buffer<vec3f, memory_space_t<P>> compute_normals(const P& policy, const pinhole_camera& camera,
                                                 const depth_view& depth) {
  constexpr const char* where = "disc::compute_normals";
  validate(camera, where);
  detail::validate_depth(policy, camera, depth, where);
  return detail::normals_unchecked(policy, camera, depth, rigid_transform{});
}

/// compute_normals rotated into the world frame by the camera-to-world pose (checked finite and
/// rigid).
template <execution_policy P>
buffer<vec3f, memory_space_t<P>> compute_normals(const P& policy, const pinhole_camera& camera,
                                                 const depth_view& depth,
                                                 const Eigen::Matrix4f& camera_to_world) {
  constexpr const char* where = "disc::compute_normals";
  validate(camera, where);
  const rigid_transform pose = to_rigid_transform(camera_to_world, where);
  detail::validate_depth(policy, camera, depth, where);
  return detail::normals_unchecked(policy, camera, depth, pose);
}

/// Per-voxel normal and viewing direction, in the policy's memory.
template <memory_space M>
struct voxel_normals {
  buffer<vec3f, M> normal;         ///< normalised sum of the points' normals, or zero
  buffer<vec3f, M> view_dir;       ///< normalised sum of unit camera-to-point directions
  buffer<std::uint32_t, M> count;  ///< points per voxel
};

namespace detail {

/// Writes s[i] = the contribution of point ord[i] (in voxel order) to its voxel's sums.
struct write_point_normal_sum {
  view<const std::uint32_t> ord;
  view<const vec3f> normals, points;
  vec3f camera_centre;
  view<voxel_normal_sum> s;
  DISC_HD void operator()(std::size_t i) const {
    const std::uint32_t j = ord[i];
    s[i] = {normals[j], normalized_or_zero(points[j] - camera_centre), 1u};
  }
};

/// Writes voxel rk[i]'s normalised sums and count from run i, skipping runs of no voxel (keys
/// >= voxel_count).
struct write_voxel_normal {
  view<const std::uint32_t> rk;
  std::size_t voxel_count;
  view<const voxel_normal_sum> rs;
  view<vec3f> on, ov;
  view<std::uint32_t> oc;
  DISC_HD void operator()(std::size_t i) const {
    const std::uint32_t v = rk[i];
    if (v >= voxel_count) return;
    on[v] = normalized_or_zero(rs[i].normal);
    ov[v] = normalized_or_zero(rs[i].view_dir);
    oc[v] = rs[i].count;
  }
};

}  // namespace detail

/// Sums, per voxel v in [0, voxel_count), the normals of the points i with point_voxel[i] == v
/// and their unit viewing directions (point - camera_centre, normalised), then normalises both
/// sums (zero when a sum vanishes). Points with point_voxel >= voxel_count (e.g.
/// voxel_grid::no_voxel) are skipped. The sum runs in a fixed order (points sorted stably by
/// voxel), so each backend is deterministic. Throws disc::error for sizes that differ, a
/// non-finite camera centre or unreachable memory.
template <execution_policy P, viewable Points, viewable Normals, viewable PointVoxel>
voxel_normals<memory_space_t<P>> accumulate_voxel_normals(const P& policy, Points&& points_arg,
                                                          Normals&& normals_arg,
                                                          PointVoxel&& point_voxel_arg,
                                                          std::size_t voxel_count,
                                                          vec3f camera_centre) {
  using M = memory_space_t<P>;
  constexpr const char* where = "disc::accumulate_voxel_normals";
  view<const vec3f> points = as_view(points_arg);
  view<const vec3f> normals = as_view(normals_arg);
  view<const std::uint32_t> pv = as_view(point_voxel_arg);
  require(normals.size() == points.size() && pv.size() == points.size(), where,
          "points, normals and point_voxel have " + std::to_string(points.size()) + ", "
              + std::to_string(normals.size()) + " and " + std::to_string(pv.size()) + " elements");
  require(is_finite(camera_centre), where, "camera centre is not finite");
  require(points.size() < 0xffffffffu, where, "at most 2^32 - 2 points");
  detail::require_accessible(policy, points, where, "points");
  detail::require_accessible(policy, normals, where, "normals");
  detail::require_accessible(policy, pv, where, "point_voxel");
  const std::size_t n = points.size();
  buffer<std::uint32_t, M> keys(policy, n), order(policy, n), run_keys(policy, n);
  buffer<detail::voxel_normal_sum, M> sums(policy, n), run_sums(policy, n);
  copy(policy, pv, keys);
  sequence(policy, order, 0u);
  sort_by_key(policy, keys, order);
  for_each_index(
      policy, n,
      detail::write_point_normal_sum{order.view(), normals, points, camera_centre, sums.view()});
  const std::size_t runs = reduce_by_key(policy, keys, sums, run_keys, run_sums, plus{});
  voxel_normals<M> r{buffer<vec3f, M>(policy, voxel_count), buffer<vec3f, M>(policy, voxel_count),
                     buffer<std::uint32_t, M>(policy, voxel_count)};
  fill(policy, r.normal, vec3f{0, 0, 0});
  fill(policy, r.view_dir, vec3f{0, 0, 0});
  fill(policy, r.count, 0u);
  for_each_index(policy, runs,
                 detail::write_voxel_normal{run_keys.view(), voxel_count, run_sums.view(),
                                            r.normal.view(), r.view_dir.view(), r.count.view()});
  return r;
}

}  // namespace disc

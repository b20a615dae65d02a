// disc::pinhole_camera and disc::rigid_transform: the intrinsics and pose of one frame, as small
// PODs that kernels capture by value. Eigen is accepted at the boundary and converted at entry.
#pragma once

#include <disc/core/config.hpp>
#include <disc/core/error.hpp>
#include <disc/core/exact_arithmetic.hpp>
#include <disc/core/vec.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <cstddef>
#include <string>
#include <string_view>

namespace disc {

/// A pinhole camera with pixel centres at integer coordinates: pixel (u, v) (column u, row v) at
/// depth z is the camera-frame point ((u - cx) z / fx, (v - cy) z / fy, z) (x right, y down, z
/// forward, the OpenCV convention of Replica, 7-Scenes, ScanNet and TUM).
struct pinhole_camera {
  float fx = 0, fy = 0;  ///< focal lengths in pixels, positive and finite
  float cx = 0, cy = 0;  ///< principal point in pixels, finite
  int width = 0;         ///< image columns, positive
  int height = 0;        ///< image rows, positive

  /// The camera-frame point of pixel (u, v) at depth z, rounded identically on both backends.
  DISC_HD vec3f unproject(float u, float v, float z) const {
    using detail::div_rn, detail::mul_rn, detail::sub_rn;
    return {div_rn(mul_rn(sub_rn(u, cx), z), fx), div_rn(mul_rn(sub_rn(v, cy), z), fy), z};
  }
  /// The (unnormalised) viewing ray through pixel (u, v): unproject(u, v, 1).
  DISC_HD vec3f ray(float u, float v) const { return unproject(u, v, 1.0f); }
  /// width * height.
  DISC_HD std::size_t pixel_count() const {
    return static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  }
};

/// Throws disc::error(where, ...) unless fx, fy are positive and finite, cx, cy finite and the
/// image size positive.
inline void validate(const pinhole_camera& c, std::string_view where) {
  require(std::isfinite(c.fx) && std::isfinite(c.fy) && c.fx > 0 && c.fy > 0, where,
          "camera focal lengths must be positive and finite, got fx = " + std::to_string(c.fx)
              + ", fy = " + std::to_string(c.fy));
  require(std::isfinite(c.cx) && std::isfinite(c.cy), where,
          "camera principal point must be finite");
  require(c.width > 0 && c.height > 0, where,
          "camera image size must be positive, got " + std::to_string(c.width) + " x "
              + std::to_string(c.height));
}

/// A rigid transform p -> R p + t stored row-major as 3 x 4 floats (R | t); trivially copyable.
/// Both maps round every product and sum as written (no fused multiply-add on the device), so a
/// back-projected point, and the voxel it falls in, is bit-identical on disc::host and disc::cuda.
struct rigid_transform {
  float m[12] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};

  /// R p + t.
  DISC_HD vec3f apply(vec3f p) const {
    const vec3f r = rotate(p);
    return {detail::add_rn(r.x, m[3]), detail::add_rn(r.y, m[7]), detail::add_rn(r.z, m[11])};
  }
  /// R d (directions and normals).
  DISC_HD vec3f rotate(vec3f d) const { return {row(0, d), row(1, d), row(2, d)}; }
  /// t (for a camera-to-world pose: the camera centre in the world).
  DISC_HD vec3f translation() const { return {m[3], m[7], m[11]}; }

 private:
  DISC_HD float row(int i, vec3f d) const {
    using detail::add_rn, detail::mul_rn;
    return add_rn(add_rn(mul_rn(m[4 * i], d.x), mul_rn(m[4 * i + 1], d.y)),
                  mul_rn(m[4 * i + 2], d.z));
  }
};

/// The default tolerance of to_rigid_transform: |R^T R - I| entries, |det R - 1| and the last row.
inline constexpr float rigid_tolerance = 1e-3f;

/// Converts a 4 x 4 camera-to-world matrix, checking it: every entry finite, R^T R = I and
/// det R = 1 within `tolerance` (entry-wise), last row (0, 0, 0, 1) within `tolerance`. Throws
/// disc::error(where, ...) naming the problem otherwise.
inline rigid_transform to_rigid_transform(const Eigen::Matrix4f& pose, std::string_view where,
                                          float tolerance = rigid_tolerance) {
  require(pose.allFinite(), where, "pose has a NaN or infinite entry");
  const Eigen::Matrix3f r = pose.topLeftCorner<3, 3>();
  const float orth = (r.transpose() * r - Eigen::Matrix3f::Identity()).cwiseAbs().maxCoeff();
  require(orth <= tolerance, where,
          "pose is not rigid: |R^T R - I| = " + std::to_string(orth) + " exceeds tolerance "
              + std::to_string(tolerance));
  const float det = r.determinant();
  require(std::abs(det - 1.0f) <= tolerance, where,
          "pose is not a rotation: det R = " + std::to_string(det));
  const float row = (pose.row(3) - Eigen::RowVector4f(0, 0, 0, 1)).cwiseAbs().maxCoeff();
  require(row <= tolerance, where, "pose's last row is not (0, 0, 0, 1)");
  rigid_transform t;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 4; ++j)
      t.m[4 * i + j] = pose(i, j);
  return t;
}

/// to_rigid_transform of an Eigen isometry.
inline rigid_transform to_rigid_transform(const Eigen::Isometry3f& pose, std::string_view where,
                                          float tolerance = rigid_tolerance) {
  return to_rigid_transform(Eigen::Matrix4f(pose.matrix()), where, tolerance);
}

}  // namespace disc

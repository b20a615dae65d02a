// disc_demo --snapshot: a picture of the final map, for the README. Every voxel of every alive
// instance below a cut height (the ceilings would hide the rooms) is splatted as a square into
// a z-buffer of an oblique perspective view fitted to the map; shading comes from normals of the
// z-buffer itself (Lambert plus ambient, dark outlines at depth steps), colour from the instance.
#pragma once

#include "quality.hpp"

#include <disc/io/color_image.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace disc_demo {

struct snapshot_view {
  int width = 1280, height = 960;
  float cut_height = 2.2f;  ///< voxels whose centre is higher are left out
};

namespace detail {

/// A saturated colour per instance: hues spread by the golden angle.
inline Eigen::Vector3f instance_colour(std::uint32_t id) {
  const float h = std::fmod(static_cast<float>(id) * 0.618034f, 1.0f) * 6.0f, s = 0.65f;
  const float c = s, x = c * (1 - std::abs(std::fmod(h, 2.0f) - 1)), m = 1 - s * 0.9f;
  const int k = static_cast<int>(h) % 6;
  const Eigen::Vector3f rgb = k == 0   ? Eigen::Vector3f(c, x, 0)
                              : k == 1 ? Eigen::Vector3f(x, c, 0)
                              : k == 2 ? Eigen::Vector3f(0, c, x)
                              : k == 3 ? Eigen::Vector3f(0, x, c)
                              : k == 4 ? Eigen::Vector3f(x, 0, c)
                                       : Eigen::Vector3f(c, 0, x);
  return rgb + Eigen::Vector3f::Constant(m - 0.1f);
}

/// A perspective camera looking at the map from above one side, its focal length fitted so
/// that every point fits the image.
struct oblique_camera {
  Eigen::Matrix3f world_to_cam;
  Eigen::Vector3f eye;
  float f = 1, cx = 0, cy = 0;

  oblique_camera(const std::vector<Eigen::Vector3f>& pts, const snapshot_view& v) {
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
    for (const auto& p : pts)
      lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    const Eigen::Vector3f centre = 0.5f * (lo + hi);
    const float size = std::max(hi.x() - lo.x(), hi.y() - lo.y());
    eye = centre + Eigen::Vector3f(-0.25f * size, -0.75f * size, 1.0f * size);
    const Eigen::Vector3f fwd = (centre - eye).normalized();
    const Eigen::Vector3f right = fwd.cross(Eigen::Vector3f::UnitZ()).normalized();
    world_to_cam.row(0) = right;
    world_to_cam.row(1) = fwd.cross(right);
    world_to_cam.row(2) = fwd;
    cx = 0.5f * static_cast<float>(v.width), cy = 0.5f * static_cast<float>(v.height);
    f = std::numeric_limits<float>::max();
    for (const auto& p : pts) {  // the tightest fit of a 4 % margin
      const Eigen::Vector3f q = world_to_cam * (p - eye);
      if (q.z() <= 0) continue;
      if (std::abs(q.x()) > 0) f = std::min(f, 0.96f * cx * q.z() / std::abs(q.x()));
      if (std::abs(q.y()) > 0) f = std::min(f, 0.96f * cy * q.z() / std::abs(q.y()));
    }
  }
};

/// Shade of pixel (u, v) from the z-buffer's normal (camera frame): dark where the depth jumps
/// by more than `step` between neighbours, -1 at the border or next to empty pixels.
inline float shade(const std::vector<float>& z, int w, int h, int u, int v, const oblique_camera& c,
                   float step) {
  if (u < 1 || v < 1 || u + 1 >= w || v + 1 >= h) return -1;
  const auto at = [&](int du, int dv) {
    const float d = z[static_cast<std::size_t>((v + dv) * w + u + du)];
    return Eigen::Vector3f((float(u + du) - c.cx) / c.f * d, (float(v + dv) - c.cy) / c.f * d, d);
  };
  const Eigen::Vector3f p = at(0, 0), a = at(1, 0) - at(-1, 0), b = at(0, 1) - at(0, -1);
  if (!std::isfinite(a.squaredNorm() + b.squaredNorm())) return -1;
  if (std::max(std::abs(a.z()), std::abs(b.z())) > step) return 0.25f;  // an outline
  Eigen::Vector3f n = a.cross(b).normalized();
  if (n.dot(p) > 0) n = -n;
  const Eigen::Vector3f light = Eigen::Vector3f(-0.4f, -0.8f, -0.45f).normalized();
  return 0.4f + 0.6f * std::max(0.0f, n.dot(light));
}

}  // namespace detail

/// The picture of `pred`'s voxels (voxel size `voxel_size`) below view.cut_height.
inline disc::io::color_image render_snapshot(const predicted_instances& pred, float voxel_size,
                                             const snapshot_view& view = {}) {
  std::vector<Eigen::Vector3f> pts;
  std::vector<std::uint32_t> owner;
  for (std::size_t p = 0; p < pred.ids.size(); ++p)
    for (disc::voxel_key k : pred.voxels[p]) {
      const disc::vec3f c = k.centre(voxel_size);
      if (c.z > view.cut_height) continue;
      pts.emplace_back(c.x, c.y, c.z);
      owner.push_back(pred.ids[p]);
    }
  const int w = view.width, h = view.height;
  disc::io::color_image img{w, h, 3, std::vector<std::uint8_t>(std::size_t(w) * h * 3, 255)};
  if (pts.empty()) return img;
  const detail::oblique_camera cam(pts, view);
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<float> z(std::size_t(w) * h, inf);
  std::vector<std::uint32_t> id(z.size(), 0);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3f q = cam.world_to_cam * (pts[i] - cam.eye);
    if (q.z() <= 0) continue;
    const float u = cam.f * q.x() / q.z() + cam.cx, v = cam.f * q.y() / q.z() + cam.cy;
    const int r = std::max(1, static_cast<int>(std::ceil(0.75f * cam.f * voxel_size / q.z())));
    for (int y = std::max(0, int(v) - r); y <= std::min(h - 1, int(v) + r); ++y)
      for (int x = std::max(0, int(u) - r); x <= std::min(w - 1, int(u) + r); ++x) {
        const std::size_t k = std::size_t(y) * w + x;
        if (q.z() < z[k]) z[k] = q.z(), id[k] = owner[i];
      }
  }
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const std::size_t k = std::size_t(v) * w + u;
      if (!(z[k] < inf)) continue;
      const float s = detail::shade(z, w, h, u, v, cam, 4.0f * voxel_size);
      const Eigen::Vector3f c = detail::instance_colour(id[k]) * (s < 0 ? 0.7f : s);
      for (int ch = 0; ch < 3; ++ch)
        img.rgb[k * 3 + ch] = static_cast<std::uint8_t>(std::clamp(c[ch], 0.0f, 1.0f) * 255.0f);
    }
  return img;
}

}  // namespace disc_demo

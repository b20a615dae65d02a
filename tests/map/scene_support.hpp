// A tiny analytic test world for the mapper tests: axis-aligned boxes ray cast into depth and
// instance labels, and synthetic DINO / CLIP patch grids whose patches carry their instances'
// directions (a constant direction per object plus per-view noise), so the truth is known.
#pragma once

#include "../support/test_support.hpp"

#include <disc/map/mapper.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace map_scene_test {

constexpr int W = 160, H = 120;
constexpr std::uint32_t patch = 8, grid_rows = H / patch, grid_cols = W / patch;
constexpr std::uint32_t channels = 16;

struct box_object {
  disc::vec3f lo, hi;
  int id;  ///< object id (> 0); its masks carry it unless a test remaps them
};

inline disc::pinhole_camera camera() {
  return {100.0f, 100.0f, 79.5f, 59.5f, W, H};
}

/// A camera at `eye` looking at `target` (OpenCV axes: x right, y down, z forward), world z up.
inline Eigen::Matrix4f look_at(Eigen::Vector3f eye, Eigen::Vector3f target) {
  const Eigen::Vector3f z = (target - eye).normalized();
  Eigen::Vector3f x = z.cross(Eigen::Vector3f(0, 0, 1));
  if (x.norm() < 1e-6f) x = Eigen::Vector3f(1, 0, 0);
  x.normalize();
  const Eigen::Vector3f y = z.cross(x);
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  m.block<3, 1>(0, 0) = x;
  m.block<3, 1>(0, 1) = y;
  m.block<3, 1>(0, 2) = z;
  m.block<3, 1>(0, 3) = eye;
  return m;
}

/// Depth and object id of every pixel (0 = background, depth 0).
struct rendering {
  std::vector<float> depth;
  std::vector<int> object;
};

/// Every box is rendered shifted by this much. Faces at round coordinates would lie exactly on
/// voxel boundaries, where a point's voxel depends on the last bit of its back-projection, which
/// FMA contraction on the GPU (and not on the host) changes: the H100 run of 2026-12-13 lost
/// face voxels between views that way. Real surfaces are not aligned to the voxel grid.
constexpr float scene_shift[3] = {0.0043f, 0.0061f, 0.0037f};

inline rendering render(const std::vector<box_object>& boxes, const Eigen::Matrix4f& pose) {
  rendering r{std::vector<float>(W * H, 0.0f), std::vector<int>(W * H, 0)};
  const auto cam = camera();
  const Eigen::Vector3f o = pose.block<3, 1>(0, 3);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const disc::vec3f rc = cam.ray(static_cast<float>(u), static_cast<float>(v));
      const Eigen::Vector3f d = pose.block<3, 3>(0, 0) * Eigen::Vector3f(rc.x, rc.y, rc.z);
      float best = std::numeric_limits<float>::infinity();
      int who = 0;
      for (const auto& b : boxes) {
        float t0 = 0, t1 = best;
        const float lo[3] = {b.lo.x + scene_shift[0], b.lo.y + scene_shift[1],
                             b.lo.z + scene_shift[2]};
        const float hi[3] = {b.hi.x + scene_shift[0], b.hi.y + scene_shift[1],
                             b.hi.z + scene_shift[2]};
        bool hit = true;
        for (int a = 0; a < 3 && hit; ++a) {
          const float inv = 1.0f / d[a];
          float ta = (lo[a] - o[a]) * inv, tb = (hi[a] - o[a]) * inv;
          if (ta > tb) std::swap(ta, tb);
          t0 = std::max(t0, ta);
          t1 = std::min(t1, tb);
          hit = t0 <= t1;
        }
        if (hit && t0 > 0 && t0 < best) {
          best = t0;
          who = b.id;
        }
      }
      if (who) {
        const auto i = static_cast<std::size_t>(v * W + u);
        r.depth[i] = best;  // z of a unit-z ray is the depth
        r.object[i] = who;
      }
    }
  return r;
}

/// Unit feature directions per object id (seeded), and a grid whose patches are the
/// pixel-weighted mean of their objects' directions plus noise.
struct feature_model {
  std::vector<std::vector<float>> direction;  ///< [object id] -> channels values
  explicit feature_model(std::uint64_t seed, int objects) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<float> g;
    direction.assign(static_cast<std::size_t>(objects) + 1, std::vector<float>(channels));
    for (auto& d : direction) {
      float n = 0;
      for (auto& x : d) {
        x = g(rng);
        n += x * x;
      }
      for (auto& x : d)
        x /= std::sqrt(n);
    }
  }
  std::vector<float> grid(const std::vector<int>& object, std::uint64_t seed, float noise) const {
    std::vector<float> f(grid_rows * grid_cols * channels, 0.0f);
    std::mt19937_64 rng(seed);
    std::normal_distribution<float> g(0.0f, noise);
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        const std::size_t q = (static_cast<std::size_t>(v) / patch) * grid_cols + u / patch;
        const auto& d =
            direction[static_cast<std::size_t>(object[static_cast<std::size_t>(v * W + u)])];
        for (std::uint32_t c = 0; c < channels; ++c)
          f[q * channels + c] += d[c];
      }
    for (auto& x : f)
      x = x / float(patch * patch) + g(rng);
    return f;
  }
};

/// The mean of a grid's patches (a stand-in for the global embedding).
inline std::vector<float> global_of(const std::vector<float>& grid) {
  std::vector<float> m(channels, 0.0f);
  for (std::size_t i = 0; i < grid.size(); ++i)
    m[i % channels] += grid[i];
  return m;
}

/// A frame's host data and the views of it in the policy's memory.
template <class P>
struct frame_data {
  disc::buffer<float, disc::memory_space_t<P>> depth, dino, clip, clip_global;
  disc::buffer<std::int32_t, disc::memory_space_t<P>> labels;
  std::uint32_t masks = 0;
  Eigen::Matrix4f pose;

  disc::frame_input<float> input() const {
    disc::frame_input<float> f;
    f.camera = camera();
    f.depth = disc::depth_view::metres(depth, W, H);
    f.camera_to_world = pose;
    f.masks = disc::frame_masks::from_labels(labels, masks, W, H);
    f.dino = {dino, {}, grid_rows, grid_cols, channels, H, W};
    f.clip = {clip, clip_global, grid_rows, grid_cols, channels, H, W};
    return f;
  }
};

/// Renders `boxes` from `pose`; pixel labels come from mask_of(object id) (0 = no mask).
template <class P, class MaskOf>
frame_data<P> make_frame(const P& policy, const std::vector<box_object>& boxes,
                         const Eigen::Matrix4f& pose, const feature_model& dino,
                         const feature_model& clip, std::uint32_t masks, MaskOf mask_of,
                         std::uint64_t seed, float noise = 0.02f) {
  const rendering r = render(boxes, pose);
  std::vector<std::int32_t> labels(r.object.size());
  for (std::size_t i = 0; i < labels.size(); ++i)
    labels[i] =
        r.object[i] ? mask_of(r.object[i], static_cast<int>(i % W), static_cast<int>(i / W)) : 0;
  const auto cg = clip.grid(r.object, seed * 7 + 1, noise);
  return {disc_test::on(policy, r.depth),
          disc_test::on(policy, dino.grid(r.object, seed, noise)),
          disc_test::on(policy, cg),
          disc_test::on(policy, global_of(cg)),
          disc_test::on(policy, labels),
          masks,
          pose};
}

/// A frame's counters in one line, for failure messages.
inline std::string describe(const disc::frame_stats& st) {
  return "masks " + std::to_string(st.masks) + " kept " + std::to_string(st.segments_kept)
         + " used " + std::to_string(st.segments_used) + " active " + std::to_string(st.active)
         + " pairs " + std::to_string(st.overlapping_pairs) + " unions " + std::to_string(st.unions)
         + " associated " + std::to_string(st.associated) + " new "
         + std::to_string(st.new_instances) + " merged " + std::to_string(st.merged) + " instances "
         + std::to_string(st.instances) + " voxels " + std::to_string(st.voxels);
}

/// A mapper config for these small scenes: 2 cm voxels, no observation filter.
inline disc::mapper_config small_config() {
  disc::mapper_config c;
  c.frontend.voxel_size = 0.02f;
  c.frontend.filter.min_area = 10;
  c.frontend.filter.min_depth_points = 10;
  c.frontend.dbscan_eps = 0.08f;
  c.frontend.dbscan_min_points = 4;
  c.min_observations = 1;
  return c;
}

}  // namespace map_scene_test

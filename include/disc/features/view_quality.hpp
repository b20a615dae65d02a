// View quality of a frame's observations (DISC paper): Q = S_geo * S_sem * S_dist with
//   S_geo  = S_size * S_angle,
//   S_size = min(lambda * |M| / (H * W), size_cap)            (plateau against camera-at-wall),
//   S_angle = mean over the segment's voxels of max(0, -r_v . n_v),
//   S_sem  = clamp(ReLU(cos(pooled feature, global embedding)), 0, 1),
//   S_dist = dist_offset + dist_scale * mean of D inside the mask.
// Every factor is returned so that callers can log why an observation won or lost.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/copy.hpp>
#include <disc/core/detail/segmented_reduce.hpp>
#include <disc/core/numeric.hpp>
#include <disc/features/mask_pooling.hpp>
#include <disc/features/patch_grid.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

namespace disc {

/// The constants of Q; the defaults are the paper's.
struct view_quality_config {
  float size_lambda = 3.3f;  ///< lambda of S_size
  float size_cap = 1.0f;     ///< the plateau of S_size
  float dist_offset = 0.5f;  ///< S_dist = dist_offset + dist_scale * mean D
  float dist_scale = 0.5f;
  float angle_without_voxels = 1.0f;  ///< S_angle of a segment with no voxels (or no geometry)
};

/// The factors of one observation's quality; all 0 for a mask without pixels.
struct quality_factors {
  float size = 0, angle = 0, geo = 0, sem = 0, dist = 0;
  float quality = 0;  ///< geo * sem * dist
};

/// Per-segment voxel geometry, CSR over the frame's masks, in the policy's memory: the voxels of
/// segment k are [offsets[k], offsets[k+1]); voxel v has viewing ray rays[3v..3v+2] (camera to
/// voxel) and normal normals[3v..3v+2]. Neither needs unit length (both are normalised; a zero
/// vector contributes 0). All views empty: S_angle = angle_without_voxels for every segment.
struct segment_geometry {
  view<const std::uint32_t> offsets;  ///< count + 1 values, nondecreasing, last = voxels
  view<const float> rays;             ///< 3 * voxels
  view<const float> normals;          ///< 3 * voxels
};

namespace detail {
DISC_HD inline float facing(const float* r, const float* n) {
  const float rn = sqrtf(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
  const float nn = sqrtf(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  if (!(rn > 0.0f) || !(nn > 0.0f)) return 0.0f;
  const float c = -(r[0] * n[0] + r[1] * n[1] + r[2] * n[2]) / (rn * nn);
  return c > 0.0f ? c : 0.0f;
}

/// S_angle's term of voxel v.
struct facing_of_voxel {
  view<const float> rays, normals;
  DISC_HD float operator()(std::size_t v) const {
    return facing(rays.data() + 3 * v, normals.data() + 3 * v);
  }
};

/// Partial sums of x . g and x . x for a pooled feature x and the global embedding g.
struct dot_and_norm {
  float dot = 0, sq = 0;
  DISC_HD friend dot_and_norm operator+(dot_and_norm a, dot_and_norm b) {
    return {a.dot + b.dot, a.sq + b.sq};
  }
};

/// Element i of the count x channels pooled features against the global embedding.
template <class T>
struct cosine_terms {
  view<const float> features;
  view<const T> global;
  std::size_t channels;
  DISC_HD dot_and_norm operator()(std::size_t i) const {
    const float x = features[i];
    return {x * to_float(global[i % channels]), x * x};
  }
};

/// Whether offset k breaks the geometry's CSR: decreases, or (the last) is not the voxel count.
struct is_bad_geometry_offset {
  view<const std::uint32_t> off;
  std::uint32_t count, voxels;
  DISC_HD std::size_t operator()(std::size_t k) const {
    if (k == count) return off[k] != voxels;
    return off[k] > off[k + 1];
  }
};

template <execution_policy P>
void validate_geometry(const P& policy, const segment_geometry& g, std::uint32_t count,
                       const char* where, bool scan_offsets = true) {
  if (g.offsets.empty() && g.rays.empty() && g.normals.empty()) return;
  require(g.offsets.size() == std::size_t{count} + 1, where,
          "geometry offsets has " + std::to_string(g.offsets.size()) + " values but "
              + std::to_string(count) + " masks need " + std::to_string(count + 1));
  require(g.rays.size() == g.normals.size() && g.rays.size() % 3 == 0, where,
          "geometry rays (" + std::to_string(g.rays.size()) + ") and normals ("
              + std::to_string(g.normals.size()) + ") must be equal multiples of 3");
  require_accessible(policy, g.offsets, where, "geometry offsets");
  require_accessible(policy, g.rays, where, "geometry rays");
  require_accessible(policy, g.normals, where, "geometry normals");
  // The quality kernel reads rays and normals at every offset: a decreasing pair or a last
  // offset other than the voxel count would read outside them.
  if (!scan_offsets) return;
  const auto voxels = static_cast<std::uint32_t>(g.rays.size() / 3);
  const std::size_t bad =
      transform_reduce(policy, count + std::size_t{1},
                       is_bad_geometry_offset{g.offsets, count, voxels}, std::size_t{0});
  require(bad == 0, where,
          "geometry offsets must be nondecreasing and end at the voxel count "
              + std::to_string(voxels));
}
/// The quality factors of mask k from its pooled sums (see the file comment): the last pass of
/// view_quality.
struct quality_of_mask {
  view<quality_factors> q;
  view<const dot_and_norm> cos_v;
  view<const float> facing_v;
  view<const std::uint32_t> pixels;
  view<const float> mean_d;
  view<const std::uint32_t> off;
  view_quality_config cfg;
  view<const float> g_sq;  ///< one value: the global embedding's squared length
  float frame;
  bool has_geometry;
  DISC_HD void operator()(std::size_t k) const {
    quality_factors r{};
    if (pixels[k] != 0) {
      r.size = fminf(cfg.size_lambda * static_cast<float>(pixels[k]) / frame, cfg.size_cap);
      r.angle = cfg.angle_without_voxels;
      if (has_geometry && off[k + 1] > off[k])
        r.angle = facing_v[k] / static_cast<float>(off[k + 1] - off[k]);
      const dot_and_norm c = cos_v[k];
      const float cosine = c.sq > 0.0f ? c.dot / (sqrtf(c.sq) * sqrtf(g_sq[0])) : 0.0f;
      r.sem = fminf(fmaxf(cosine, 0.0f), 1.0f);
      r.dist = cfg.dist_offset + cfg.dist_scale * mean_d[k];
      r.geo = r.size * r.angle;
      r.quality = r.geo * r.sem * r.dist;
    }
    q[k] = r;
  }
};
}  // namespace detail

/// The quality factors of every mask of `pooled` (pooled from `grid` with its distinctiveness
/// map), against `grid.global_embedding`. Throws `disc::error` ("disc::view_quality: ...") on an
/// invalid grid or global embedding (wrong size, non-finite or zero), pooled features of another
/// channel count, inconsistent geometry sizes, or geometry offsets that decrease or do not end
/// at rays.size() / 3. Blocks.
template <execution_policy P, feature_scalar T>
buffer<quality_factors, memory_space_t<P>> view_quality(
    const P& policy, const patch_grid<T>& grid, const pooled_masks<memory_space_t<P>>& pooled,
    const segment_geometry& geometry = {}, const view_quality_config& config = {}) {
  constexpr const char* where = "disc::view_quality";
  validate(policy, grid, where, /*need_global=*/true);
  detail::validate_geometry(policy, geometry, pooled.count, where);
  return view_quality(policy, unchecked, grid, pooled, geometry, config);
}

namespace detail {
/// view_quality's passes with the global embedding's squared length in device memory (g_sq,
/// one value, positive: the caller's check), so nothing waits for the device.
template <execution_policy P, feature_scalar T>
buffer<quality_factors, memory_space_t<P>> view_quality_with(
    const P& policy, const patch_grid<T>& grid, const pooled_masks<memory_space_t<P>>& pooled,
    const segment_geometry& geometry, const view_quality_config& config, view<const float> g_sq) {
  using M = memory_space_t<P>;
  const std::size_t channels = grid.channels;
  buffer<dot_and_norm, M> cosines(policy, pooled.count);
  reduce_rows(policy, channels,
              cosine_terms<T>{pooled.features.view(), grid.global_embedding, channels},
              cosines.view());
  const bool has_geometry = !geometry.offsets.empty();
  buffer<float, M> facing(policy, has_geometry ? pooled.count : 0);
  if (has_geometry)
    reduce_segments(policy, geometry.offsets, facing_of_voxel{geometry.rays, geometry.normals},
                    facing.view());
  buffer<quality_factors, M> out(policy, pooled.count);
  for_each_index(policy, pooled.count,
                 quality_of_mask{out.view(), cosines.view(), facing.view(), pooled.pixels.view(),
                                 pooled.mean_distinctiveness.view(), geometry.offsets, config, g_sq,
                                 static_cast<float>(grid.layout().pixel_count()), has_geometry});
  return out;
}

/// The squared length of `grid`'s global embedding into g_sq (one value). Asynchronous.
template <execution_policy P, feature_scalar T>
void global_square(const P& policy, const patch_grid<T>& grid, view<float> g_sq) {
  const auto g = grid.global_embedding;
  transform_reduce_into(policy, g.size(), square_of<T>{g}, 0.0f, plus{}, g_sq);
}
}  // namespace detail

/// view_quality without the scans of the grid's values and the geometry's offsets (see
/// disc::unchecked_t).
template <execution_policy P, feature_scalar T>
buffer<quality_factors, memory_space_t<P>> view_quality(
    const P& policy, unchecked_t, const patch_grid<T>& grid,
    const pooled_masks<memory_space_t<P>>& pooled, const segment_geometry& geometry = {},
    const view_quality_config& config = {}) {
  constexpr const char* where = "disc::view_quality";
  validate(policy, unchecked, grid, where, /*need_global=*/true);
  require(pooled.channels == grid.channels, where,
          "pooled features have " + std::to_string(pooled.channels) + " channels but the grid "
              + std::to_string(grid.channels));
  detail::validate_geometry(policy, geometry, pooled.count, where, /*scan_offsets=*/false);
  buffer<float, memory_space_t<P>> g_sq(policy, 1);
  detail::global_square(policy, grid, g_sq.view());
  const auto [sq] = read_each(policy, g_sq.view());
  require(sq > 0.0f, where, "global_embedding has zero length");
  return detail::view_quality_with(policy, grid, pooled, geometry, config, g_sq.view());
}

}  // namespace disc

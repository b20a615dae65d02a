// A geometric segmenter for frames without a model: connected regions of pixels whose
// neighbours lie on the same smooth surface (no depth jump, similar normals), as an instance
// label image. It lets real sequences be mapped for their geometry alone (disc_replay's
// fallback, the mapper's real-data tests).
#pragma once

#include <disc/cluster/detail/union_find.hpp>
#include <disc/core/detail/sorted_search.hpp>
#include <disc/geometry/normals.hpp>

#include <cmath>
#include <cstdint>
#include <string>

namespace disc {

namespace detail {
DISC_HD inline bool has_normal(view<const vec3f> n, std::size_t p) {
  return squared_norm(n[p]) > 0.0f;
}
}  // namespace detail

/// Thresholds of depth_segments.
struct depth_segment_config {
  float max_depth_jump = 0.03f;    ///< neighbours connect when |z - z'| <= this fraction of z
  float max_normal_angle = 0.35f;  ///< ... and their normals differ by at most this (radians)
  std::uint32_t min_pixels = 400;  ///< smaller regions stay unlabelled
};

/// The label image of depth_segments: labels[p] in [0, count], 0 = none.
template <memory_space M>
struct depth_segmentation {
  buffer<std::int32_t, M> labels;
  std::uint32_t count = 0;
};

namespace detail {

/// Unites pixel p with its right and lower neighbours where both have normals and lie on one
/// smooth surface (depth jump within jump * z, normals within min_cos).
struct unite_smooth_neighbours {
  view<const vec3f> nv;
  depth_view depth;
  std::size_t w, n;
  float jump, min_cos;
  view<std::uint32_t> pv;
  DISC_HD void operator()(std::size_t p) const {
    if (!has_normal(nv, p)) return;
    const float z = depth.at(p);
    const std::size_t right = p + 1, down = p + w;
    if ((p % w) + 1 < w && has_normal(nv, right) && std::abs(depth.at(right) - z) <= jump * z
        && dot(nv[p], nv[right]) >= min_cos)
      uf_unite(pv, static_cast<std::uint32_t>(p), static_cast<std::uint32_t>(right));
    if (down < n && has_normal(nv, down) && std::abs(depth.at(down) - z) <= jump * z
        && dot(nv[p], nv[down]) >= min_cos)
      uf_unite(pv, static_cast<std::uint32_t>(p), static_cast<std::uint32_t>(down));
  }
};

/// Counts pixel p (with a normal) in the size of its region's root pv[p].
struct count_region_pixel {
  view<const vec3f> nv;
  view<const std::uint32_t> pv;
  view<std::uint32_t> sv;
  DISC_HD void operator()(std::size_t p) const {
    if (has_normal(nv, p)) atomic_fetch_add(sv[pv[p]], 1u);
  }
};

/// Whether p is the root of a region of at least min_px pixels: the regions that get labels.
struct is_large_region_root {
  view<const std::uint32_t> pv, sv;
  std::uint32_t min_px;
  DISC_HD bool operator()(std::uint32_t p) const { return pv[p] == p && sv[p] >= min_px; }
};

/// Writes pixel p's label: 1 + the rank of its root among the sorted kept roots rv, else 0.
struct write_region_label {
  view<const std::uint32_t> rv, pv;
  view<const vec3f> nv;
  view<std::int32_t> lv;
  DISC_HD void operator()(std::size_t p) const {
    const std::size_t at = sorted_find(rv, pv[p]);
    lv[p] = has_normal(nv, p) && at < rv.size() ? static_cast<std::int32_t>(at + 1) : 0;
  }
};

}  // namespace detail

/// Segments the valid-depth pixels with a normal into connected smooth regions (4-neighbours,
/// one lock-free union-find over the image); regions of at least min_pixels get labels 1, 2, ...
/// in order of their first pixel (row-major), so the result is the same on both backends.
/// Throws disc::error for an invalid camera, a depth image of another size or bad thresholds.
template <execution_policy P>
depth_segmentation<memory_space_t<P>> depth_segments(const P& policy, const pinhole_camera& camera,
                                                     const depth_view& depth,
                                                     const depth_segment_config& config = {}) {
  using M = memory_space_t<P>;
  constexpr const char* where = "disc::depth_segments";
  require(config.max_depth_jump >= 0 && std::isfinite(config.max_depth_jump), where,
          "max_depth_jump must be >= 0 and finite");
  require(config.max_normal_angle >= 0 && config.max_normal_angle <= 3.1416f, where,
          "max_normal_angle must lie in [0, pi]");
  const auto normals = compute_normals(policy, camera, depth);
  const std::size_t n = camera.pixel_count();
  buffer<std::uint32_t, M> parent(policy, n);
  sequence(policy, parent, 0u);
  auto pv = parent.view();
  for_each_index(policy, n,
                 detail::unite_smooth_neighbours{
                     normals.view(), depth, static_cast<std::size_t>(camera.width), n,
                     config.max_depth_jump, std::cos(config.max_normal_angle), pv});
  buffer<std::uint32_t, M> size(policy, n);
  fill(policy, size, 0u);
  detail::uf_flatten(policy, pv);
  for_each_index(policy, n, detail::count_region_pixel{normals.view(), pv, size.view()});
  buffer<std::uint32_t, M> roots(policy, n);
  const std::size_t k =
      select_indices(policy, n, roots,
                     detail::is_large_region_root{pv, size.view(),
                                                  config.min_pixels > 0 ? config.min_pixels : 1u});
  roots.resize(policy, k);
  depth_segmentation<M> out{buffer<std::int32_t, M>(policy, n), static_cast<std::uint32_t>(k)};
  for_each_index(policy, n,
                 detail::write_region_label{roots.view(), pv, normals.view(), out.labels.view()});
  return out;
}

}  // namespace disc

// Back-projection of the kept masks' valid pixels into world-frame points, grouped per segment
// (CSR), in pixel order within each segment, identical on both backends.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/detail/csr.hpp>
#include <disc/core/detail/sort_bits.hpp>
#include <disc/core/numeric.hpp>
#include <disc/core/sort.hpp>
#include <disc/geometry/mask_filter.hpp>

#include <cstdint>
#include <string>

namespace disc {

/// Options of backproject_segments.
struct backproject_options {
  /// Use only pixels whose column and row are multiples of `stride` (1 = every pixel).
  int stride = 1;
};

/// World-frame points of every segment as CSR: segment s owns [offsets[s], offsets[s + 1]) of
/// `points` and `pixel` (row-major pixel index of each point), ascending by pixel.
template <memory_space M>
struct segment_points {
  buffer<std::uint32_t, M> offsets;       ///< segment_count + 1 values
  buffer<vec3f, M> points;                ///< world-frame points
  buffer<std::uint32_t, M> pixel;         ///< pixel index (v * width + u) per point
  std::uint32_t segment_count = 0;        ///< kept masks
  std::size_t skipped_invalid_depth = 0;  ///< sampled mask pixels with invalid depth

  /// Number of points.
  [[nodiscard]] std::size_t size() const noexcept { return points.size(); }
};

namespace detail {

/// Maps a (segment-domain) element to its segment and pixel: for a label image the elements are
/// pixels; for a binary stack they are (segment, pixel) pairs, segment-major.
struct segment_element {
  static constexpr std::uint32_t none = 0xffffffffu;
  frame_masks masks;
  view<const std::uint32_t> segment_of_mask;
  view<const std::uint32_t> kept;
  int stride = 1;

  DISC_HD std::uint32_t segment(std::size_t e, std::size_t& pixel) const {
    const std::size_t hw = masks.pixel_count();
    std::uint32_t s;
    if (masks.is_label_image()) {
      pixel = e;
      const std::int32_t l = masks.labels[e];
      if (l <= 0 || static_cast<std::uint32_t>(l) > masks.count) return none;
      s = segment_of_mask[static_cast<std::size_t>(l - 1)];
      if (s == none) return none;
    } else {
      s = static_cast<std::uint32_t>(e / hw);
      pixel = e % hw;
      if (masks.binary[std::size_t{kept[s]} * hw + pixel] == 0) return none;
    }
    if (stride > 1) {
      const std::size_t w = static_cast<std::size_t>(masks.width);
      const std::size_t st = static_cast<std::size_t>(stride);
      if ((pixel % w) % st != 0 || (pixel / w) % st != 0) return none;
    }
    return s;
  }
};

/// Valid and invalid-depth counts, summed by a reduction.
struct depth_counts {
  std::size_t valid = 0, invalid = 0;
  DISC_HD friend depth_counts operator+(depth_counts a, depth_counts b) {
    return {a.valid + b.valid, a.invalid + b.invalid};
  }
};

/// Whether element base + i lies in a segment and its pixel has valid depth: the elements that
/// become points.
struct has_depth_point {
  segment_element el;
  depth_view depth;
  std::size_t base;
  DISC_HD bool operator()(std::uint32_t i) const {
    std::size_t p = 0;
    return el.segment(base + i, p) != segment_element::none && depth.at(p) > 0.0f;
  }
};

/// Writes the segment and pixel of selected binary-stack element base + tmp[i] (elements are
/// segment-major over hw pixels).
struct write_binary_element {
  std::size_t base;
  view<const std::uint32_t> tmp;
  std::size_t hw;
  view<std::uint32_t> k_out, p_out;
  DISC_HD void operator()(std::size_t i) const {
    const std::size_t e = base + tmp[i];
    k_out[i] = static_cast<std::uint32_t>(e / hw);
    p_out[i] = static_cast<std::uint32_t>(e % hw);
  }
};

/// Fills keys (segment) and pixel of the selected elements of a binary stack, in element order,
/// chunk by chunk so the scratch stays bounded.
template <execution_policy P>
void select_binary(const P& policy, const segment_element& el, const depth_view& depth,
                   std::size_t elements, view<std::uint32_t> keys, view<std::uint32_t> pixels) {
  const std::size_t hw = el.masks.pixel_count();
  const std::size_t chunk = hw * (hw < (std::size_t{1} << 24) ? (std::size_t{1} << 24) / hw : 1);
  buffer<std::uint32_t, memory_space_t<P>> scratch(policy, chunk < elements ? chunk : elements);
  auto tmp = scratch.view();
  std::size_t written = 0;
  for (std::size_t base = 0; base < elements; base += chunk) {
    const std::size_t n = elements - base < chunk ? elements - base : chunk;
    const std::size_t got = select_indices(policy, n, tmp, has_depth_point{el, depth, base});
    for_each_index(policy, got,
                   write_binary_element{base, tmp, hw, keys.subview(written, got),
                                        pixels.subview(written, got)});
    written += got;
  }
}

/// The element's depth census: valid or invalid depth when it lies in a segment, else nothing.
struct count_element_depth {
  segment_element el;
  depth_view depth;
  DISC_HD depth_counts operator()(std::size_t e) const {
    std::size_t p = 0;
    if (el.segment(e, p) == segment_element::none) return depth_counts{};
    return depth.at(p) > 0.0f ? depth_counts{1, 0} : depth_counts{0, 1};
  }
};

/// Writes k[i] = the segment of selected label-image pixel pix[i].
struct write_pixel_segment {
  segment_element el;
  view<std::uint32_t> k;
  view<const std::uint32_t> pix;
  DISC_HD void operator()(std::size_t i) const {
    std::size_t p = 0;
    k[i] = el.segment(pix[i], p);
  }
};

/// The world-frame point of pixel p (row-major, w columns) at its depth.
DISC_HD inline vec3f pixel_point(const pinhole_camera& cam, const rigid_transform& pose,
                                 const depth_view& depth, std::size_t w, std::size_t p) {
  const float u = static_cast<float>(p % w), v = static_cast<float>(p / w);
  return pose.apply(cam.unproject(u, v, depth.at(p)));
}

/// Writes pts[i] = the world-frame point of pixel pix[i] (row-major, w columns) at its depth.
struct unproject_pixel {
  view<const std::uint32_t> pix;
  std::size_t w;
  view<vec3f> pts;
  rigid_transform pose;
  pinhole_camera cam;
  depth_view depth;
  DISC_HD void operator()(std::size_t i) const {
    pts[i] = pixel_point(cam, pose, depth, w, pix[i]);
  }
};

/// The elements of the segment domain of `el` (pixels, or (segment, pixel) pairs).
inline std::size_t element_count(const pinhole_camera& cam, const segment_element& el,
                                 std::uint32_t segments) {
  return el.masks.is_label_image() ? cam.pixel_count() : cam.pixel_count() * segments;
}

/// backproject_segments after its checks, with the elements' depth counts known.
template <execution_policy P>
segment_points<memory_space_t<P>> backproject_counted(const P& policy, const pinhole_camera& cam,
                                                      const depth_view& depth,
                                                      const rigid_transform& pose,
                                                      const segment_element& el,
                                                      std::uint32_t segments,
                                                      const depth_counts& counts) {
  using M = memory_space_t<P>;
  const std::size_t hw = cam.pixel_count();
  const std::size_t elements = element_count(cam, el, segments);
  segment_points<M> r;
  r.segment_count = segments;
  r.skipped_invalid_depth = counts.invalid;
  buffer<std::uint32_t, M> keys(policy, counts.valid);
  r.pixel = buffer<std::uint32_t, M>(policy, counts.valid);
  if (el.masks.is_label_image()) {
    detail::select_indices_known(policy, hw, r.pixel.view(), has_depth_point{el, depth, 0});
    for_each_index(policy, counts.valid, write_pixel_segment{el, keys.view(), r.pixel.view()});
    // stable: pixel order within a segment; one radix pass for up to 255 segments
    detail::sort_by_key_bits(policy, keys, r.pixel, detail::key_bits_for(segments));
  } else {
    select_binary(policy, el, depth, elements, keys.view(), r.pixel.view());
  }
  r.offsets = buffer<std::uint32_t, M>(policy, std::size_t{segments} + 1);
  detail::offsets_of_sorted(policy, keys.view(), r.offsets.view());
  r.points = buffer<vec3f, M>(policy, counts.valid);
  for_each_index(policy, counts.valid,
                 unproject_pixel{r.pixel.view(), static_cast<std::size_t>(cam.width),
                                 r.points.view(), pose, cam, depth});
  return r;
}

/// backproject_segments after its checks (one wait for the device: the depth counts).
template <execution_policy P>
segment_points<memory_space_t<P>> backproject_unchecked(const P& policy, const pinhole_camera& cam,
                                                        const depth_view& depth,
                                                        const rigid_transform& pose,
                                                        const segment_element& el,
                                                        std::uint32_t segments) {
  const depth_counts counts =
      transform_reduce(policy, element_count(cam, el, segments), count_element_depth{el, depth},
                       depth_counts{}, plus{});
  return backproject_counted(policy, cam, depth, pose, el, segments, counts);
}

}  // namespace detail

/// The world-frame points (camera_to_world applied) of the valid-depth pixels of every kept mask
/// of `filtered` (from filter_masks on the same masks), grouped per segment in pixel order, every
/// `options.stride`-th column and row. A pixel of a binary stack in several kept masks appears
/// in each. Throws disc::error for an invalid camera, pose (non-finite or not rigid), sizes that
/// disagree, a stride < 1, a filter result of another mask count, or unreachable memory.
template <execution_policy P>
segment_points<memory_space_t<P>> backproject_segments(
    const P& policy, const pinhole_camera& camera, const depth_view& depth,
    const Eigen::Matrix4f& camera_to_world, const frame_masks& masks,
    const mask_filter_result<memory_space_t<P>>& filtered, backproject_options options = {}) {
  constexpr const char* where = "disc::backproject_segments";
  validate(camera, where);
  const rigid_transform pose = to_rigid_transform(camera_to_world, where);
  detail::validate_depth(policy, camera, depth, where);
  detail::validate_masks(policy, camera, masks, where);
  require(options.stride >= 1, where,
          "stride must be at least 1, got " + std::to_string(options.stride));
  require(filtered.segment_of_mask.size() == masks.count, where,
          "the filter result has " + std::to_string(filtered.segment_of_mask.size())
              + " masks but masks has " + std::to_string(masks.count));
  require(camera.pixel_count() < 0xffffffffu, where, "at most 2^32 - 2 pixels");
  const detail::segment_element el{masks, filtered.segment_of_mask.view(), filtered.kept.view(),
                                   options.stride};
  return detail::backproject_unchecked(policy, camera, depth, pose, el, filtered.kept_count);
}

/// backproject_segments with an Eigen isometry pose.
template <execution_policy P>
segment_points<memory_space_t<P>> backproject_segments(
    const P& policy, const pinhole_camera& camera, const depth_view& depth,
    const Eigen::Isometry3f& camera_to_world, const frame_masks& masks,
    const mask_filter_result<memory_space_t<P>>& filtered, backproject_options options = {}) {
  return backproject_segments(policy, camera, depth, Eigen::Matrix4f(camera_to_world.matrix()),
                              masks, filtered, options);
}

}  // namespace disc

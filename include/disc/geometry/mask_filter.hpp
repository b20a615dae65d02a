// Per-mask statistics of a frame (area, bounding box, valid-depth pixels) in one pass over the
// pixels, and the peers' mask filters on them.
//
// The pass visits (mask, pixel) elements in chunks of 32 consecutive ones; a chunk sums runs of
// equal masks locally (label images are mostly long runs) and adds each run to the mask's totals
// with integer atomics, so the statistics are exact and identical on both backends.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/atomic.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/copy.hpp>
#include <disc/core/numeric.hpp>
#include <disc/geometry/frame.hpp>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace disc {

/// The statistics of one mask. An empty mask has area 0 and the box (INT32_MAX, INT32_MAX) -
/// (-1, -1).
struct mask_stats {
  std::uint32_t area = 0;                                         ///< pixels in the mask
  std::uint32_t depth_points = 0;                                 ///< mask pixels with valid depth
  std::int32_t u_min = std::numeric_limits<std::int32_t>::max();  ///< box, inclusive columns
  std::int32_t v_min = std::numeric_limits<std::int32_t>::max();  ///< box, inclusive rows
  std::int32_t u_max = -1;                                        ///< box, inclusive columns
  std::int32_t v_max = -1;                                        ///< box, inclusive rows

  /// Box width and height in pixels (0 for an empty mask).
  DISC_HD std::int64_t box_width() const { return area ? std::int64_t{u_max} - u_min + 1 : 0; }
  DISC_HD std::int64_t box_height() const { return area ? std::int64_t{v_max} - v_min + 1 : 0; }
};

/// Why a mask was kept or dropped: the first failing rule, in the order of the enumerators.
enum class mask_verdict : std::uint8_t {
  kept,
  low_confidence,   ///< confidence < min_confidence (or NaN)
  small_area,       ///< area < min_area
  large_bbox,       ///< box area > max_bbox_ratio * image area
  extreme_aspect,   ///< longer box side > max_aspect_ratio * shorter side
  few_depth_points  ///< valid-depth pixels < min_depth_points
};

/// The verdict's name ("kept", "low_confidence", ...), for logs.
inline const char* to_string(mask_verdict v) {
  constexpr const char* names[] = {"kept",       "low_confidence", "small_area",
                                   "large_bbox", "extreme_aspect", "few_depth_points"};
  return names[static_cast<int>(v)];
}

/// Mask filter thresholds; the defaults are ConceptGraphs' (docs/api/geometry.md lists BBQ's:
/// confidence 0.95, area 500, bbox 0.75, 150 points).
struct mask_filter_config {
  float min_confidence = 0.2f;          ///< keep confidence >= this
  std::uint32_t min_area = 25;          ///< keep area >= this (pixels)
  double max_bbox_ratio = 1.0;          ///< keep box area <= this fraction of the image
  double max_aspect_ratio = 0.0;        ///< keep long side <= this * short side; 0 = off (e.g. 50)
  std::uint32_t min_depth_points = 16;  ///< keep valid-depth pixels >= this
};

/// The verdict for one mask of an image of `image_pixels` pixels.
DISC_HD inline mask_verdict classify_mask(const mask_stats& s, float confidence,
                                          const mask_filter_config& c, double image_pixels) {
  if (!(confidence >= c.min_confidence)) return mask_verdict::low_confidence;
  if (s.area < c.min_area || s.area == 0) return mask_verdict::small_area;
  const double w = static_cast<double>(s.box_width()), h = static_cast<double>(s.box_height());
  if (w * h > c.max_bbox_ratio * image_pixels) return mask_verdict::large_bbox;
  if (c.max_aspect_ratio > 0) {
    const double lo = w < h ? w : h, hi = w < h ? h : w;
    if (hi > c.max_aspect_ratio * lo) return mask_verdict::extreme_aspect;
  }
  if (s.depth_points < c.min_depth_points) return mask_verdict::few_depth_points;
  return mask_verdict::kept;
}

/// The outcome of filter_masks, in the policy's memory space. Kept masks become segments
/// 0 .. kept_count - 1 in ascending mask order.
template <memory_space M>
struct mask_filter_result {
  static constexpr std::uint32_t no_segment = 0xffffffffu;
  buffer<mask_stats, M> stats;               ///< per mask
  buffer<mask_verdict, M> verdicts;          ///< per mask
  buffer<std::uint32_t, M> segment_of_mask;  ///< per mask: its segment, or no_segment
  buffer<std::uint32_t, M> kept;             ///< kept_count values: each segment's mask, ascending
  std::uint32_t kept_count = 0;              ///< segments

  /// The verdicts copied to the host (for logging; one wait for the device).
  template <policy_for<M> P>
  [[nodiscard]] std::vector<mask_verdict> host_verdicts(const P& policy) const {
    return to_host(policy, verdicts);
  }
};

namespace detail {

/// Adds one run of a mask's pixels to its totals.
DISC_HD inline void flush_run(view<mask_stats> out, std::int64_t k, const mask_stats& a) {
  if (k < 0 || a.area == 0) return;
  mask_stats& s = out[static_cast<std::size_t>(k)];
  // A large mask's chunks flush together: combined in the warp, one atomic a field.
  atomic_add_combined(s.area, a.area);
  atomic_add_combined(s.depth_points, a.depth_points);
  atomic_min_combined(s.u_min, a.u_min);
  atomic_min_combined(s.v_min, a.v_min);
  atomic_max_combined(s.u_max, a.u_max);
  atomic_max_combined(s.v_max, a.v_max);
}

/// The statistics pass over chunks of (mask, pixel) elements; counts out-of-range labels.
struct mask_stats_kernel {
  frame_masks masks;
  depth_view depth;
  view<mask_stats> out;
  view<std::uint32_t> bad_labels;
  std::size_t chunk;

  /// Long chunks keep a host thread's atomics few. On a GPU, one thread's serial chain of
  /// dependent loads is what a chunk costs, and a label image's chunks of 32 were too few threads
  /// to hide them (65 us of a 640x480 frame, on the frame's critical path): there, chunks shrink
  /// until some 2^17 threads run, and the warp combines the flushes of a mask's chunks.
  template <class P>
  static std::size_t chunk_for(std::size_t elements) {
    if constexpr (!is_cuda_policy_v<P>) return 32;
    return std::clamp<std::size_t>(elements >> 17, 1, 32);
  }

  DISC_HD void operator()(std::size_t c) const {
    const std::size_t n = masks.element_count(), begin = c * chunk;
    const std::size_t end = begin + chunk < n ? begin + chunk : n;
    const bool labels = masks.is_label_image();
    std::int64_t run = -1;
    mask_stats acc;
    std::uint32_t bad = 0;
    for (std::size_t e = begin; e < end; ++e) {
      std::size_t pixel = 0;
      const std::int64_t k = masks.mask_of(e, pixel);
      if (labels) bad += masks.labels[e] < 0 || masks.labels[e] > std::int64_t{masks.count};
      if (k != run) {
        flush_run(out, run, acc);
        run = k;
        acc = mask_stats{};
      }
      if (k < 0) continue;
      const auto u = static_cast<std::int32_t>(pixel % static_cast<std::size_t>(masks.width));
      const auto v = static_cast<std::int32_t>(pixel / static_cast<std::size_t>(masks.width));
      ++acc.area;
      acc.depth_points += depth.at(pixel) > 0.0f;
      acc.u_min = u < acc.u_min ? u : acc.u_min;
      acc.v_min = v < acc.v_min ? v : acc.v_min;
      acc.u_max = u > acc.u_max ? u : acc.u_max;
      acc.v_max = v > acc.v_max ? v : acc.v_max;
    }
    flush_run(out, run, acc);
    if (bad) atomic_fetch_add(bad_labels[0], bad);
  }
};

/// The statistics of every mask; bad[0] (in the policy's memory; every entry of bad is zeroed)
/// counts the labels outside [0, count], which the kernel skips. Does not block.
template <execution_policy P>
buffer<mask_stats, memory_space_t<P>> mask_stats_counting(const P& policy, const frame_masks& masks,
                                                          const depth_view& depth,
                                                          view<std::uint32_t> bad) {
  buffer<mask_stats, memory_space_t<P>> stats(policy, masks.count);
  fill(policy, stats, mask_stats{});
  fill(policy, bad, 0u);
  const std::size_t n = masks.element_count();
  const std::size_t chunk = mask_stats_kernel::chunk_for<P>(n);
  for_each_index(policy, (n + chunk - 1) / chunk,
                 mask_stats_kernel{masks, depth, stats.view(), bad, chunk});
  return stats;
}

/// Throws unless none of the masks' labels was out of range (bad_count of mask_stats_counting).
inline void require_labels_in_range(std::uint32_t bad_count, const frame_masks& masks,
                                    std::string_view where) {
  require(
      bad_count == 0, where,
      std::to_string(bad_count) + " labels lie outside [0, " + std::to_string(masks.count) + "]");
}

template <execution_policy P>
buffer<mask_stats, memory_space_t<P>> mask_stats_unchecked(const P& policy,
                                                           const frame_masks& masks,
                                                           const depth_view& depth,
                                                           std::string_view where) {
  buffer<std::uint32_t, memory_space_t<P>> bad(policy, 1);
  auto stats = mask_stats_counting(policy, masks, depth, bad.view());
  require_labels_in_range(to_host(policy, bad)[0], masks, where);
  return stats;
}

}  // namespace detail

/// The statistics of every mask (area, box, valid-depth pixels), in the policy's memory. Throws
/// disc::error for an invalid camera, sizes that disagree with it, memory the policy cannot
/// reach, or labels outside [0, count].
template <execution_policy P>
buffer<mask_stats, memory_space_t<P>> compute_mask_stats(const P& policy,
                                                         const pinhole_camera& camera,
                                                         const depth_view& depth,
                                                         const frame_masks& masks) {
  constexpr const char* where = "disc::compute_mask_stats";
  validate(camera, where);
  detail::validate_depth(policy, camera, depth, where);
  detail::validate_masks(policy, camera, masks, where);
  return detail::mask_stats_unchecked(policy, masks, depth, where);
}

namespace detail {

/// Writes mask k's verdict (confidence 1 when conf is empty), and flags[k] = 1 when it is kept:
/// the flags that filter_masks scans into segment numbers.
struct classify_each_mask {
  view<const float> conf;
  view<const mask_stats> stats;
  mask_filter_config config;
  double pixels;
  view<mask_verdict> verdicts;
  view<std::uint32_t> flags;
  DISC_HD void operator()(std::size_t k) const {
    const float c = conf.empty() ? 1.0f : conf[k];
    verdicts[k] = classify_mask(stats[k], c, config, pixels);
    flags[k] = verdicts[k] == mask_verdict::kept ? 1u : 0u;
  }
};

/// With flags scanned into segment numbers: records kept mask k as its segment's mask, and
/// overwrites the segment number of a dropped one with no_segment; after the last mask, writes
/// the number of segments.
template <memory_space M>
struct mark_dropped_mask {
  view<const mask_verdict> verdicts;
  view<std::uint32_t> flags;
  view<std::uint32_t> kept;
  view<std::uint32_t> kept_count;
  DISC_HD void operator()(std::size_t k) const {
    const bool keep = verdicts[k] == mask_verdict::kept;
    if (k + 1 == flags.size()) kept_count[0] = flags[k] + (keep ? 1u : 0u);
    if (keep)
      kept[flags[k]] = static_cast<std::uint32_t>(k);
    else
      flags[k] = mask_filter_result<M>::no_segment;
  }
};

/// filter_masks up to its one read: the checks, statistics, verdicts, segment numbers and the
/// kept list (room for every mask), with counts[0] = the out-of-range labels and counts[1] =
/// the kept masks left on the device for finish_filter. A caller with more to read (the front
/// end) reads them with it.
template <execution_policy P>
mask_filter_result<memory_space_t<P>> filter_masks_unread(
    const P& policy, const pinhole_camera& camera, const depth_view& depth,
    const frame_masks& masks, const mask_filter_config& config, view<std::uint32_t> counts,
    const char* where) {
  using M = memory_space_t<P>;
  validate(camera, where);
  require(!std::isnan(config.min_confidence) && !std::isnan(config.max_bbox_ratio)
              && !std::isnan(config.max_aspect_ratio),
          where, "filter thresholds must not be NaN");
  validate_depth(policy, camera, depth, where);
  validate_masks(policy, camera, masks, where);
  mask_filter_result<M> r;
  // Out-of-range labels are skipped by the statistics kernel, so their check can wait for the
  // read that brings the number of kept masks.
  r.stats = mask_stats_counting(policy, masks, depth, counts);
  const std::uint32_t n = masks.count;
  r.verdicts = buffer<mask_verdict, M>(policy, n);
  r.segment_of_mask = buffer<std::uint32_t, M>(policy, n);
  auto flags = r.segment_of_mask.view();
  for_each_index(
      policy, n,
      classify_each_mask{masks.confidence, r.stats.view(), config,
                         static_cast<double>(camera.pixel_count()), r.verdicts.view(), flags});
  exclusive_scan(policy, flags, flags, 0u);
  r.kept = buffer<std::uint32_t, M>(policy, n);
  for_each_index(
      policy, n,
      mark_dropped_mask<M>{r.verdicts.view(), flags, r.kept.view(), counts.subview(1, 1)});
  return r;
}

/// The last step of filter_masks, with the counts of filter_masks_unread read back.
template <execution_policy P, memory_space M>
void finish_filter(const P& policy, mask_filter_result<M>& r, std::uint32_t bad_labels,
                   std::uint32_t kept, const frame_masks& masks, const char* where) {
  require_labels_in_range(bad_labels, masks, where);
  r.kept_count = kept;
  r.kept.resize(policy, kept);
}

}  // namespace detail

/// Mask statistics and the filters of `config`: a verdict per mask and the kept masks as
/// segments. Errors as compute_mask_stats, and for NaN thresholds. One wait for the device.
template <execution_policy P>
mask_filter_result<memory_space_t<P>> filter_masks(const P& policy, const pinhole_camera& camera,
                                                   const depth_view& depth,
                                                   const frame_masks& masks,
                                                   const mask_filter_config& config = {}) {
  constexpr const char* where = "disc::filter_masks";
  buffer<std::uint32_t, memory_space_t<P>> counts(policy, 2);
  auto r = detail::filter_masks_unread(policy, camera, depth, masks, config, counts.view(), where);
  const auto [bad, kept] =
      read_each(policy, counts.view().subview(0, 1), counts.view().subview(1, 1));
  detail::finish_filter(policy, r, bad, kept, masks, where);
  return r;
}

}  // namespace disc

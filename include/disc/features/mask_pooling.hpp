// Mask pooling of a patch grid: one feature per instance mask, from one pass over the frame.
//
// pooled_k = normalize( sum_q cov_kq * D_q * f_q / sum_q cov_kq * D_q )
// where cov_kq is the exact fraction of patch q inside mask k (see coverage.hpp). Without a
// distinctiveness map the weights are the coverages alone: the plain coverage-weighted mean used
// for the DINOv2 tracking descriptor.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/detail/segmented_reduce.hpp>
#include <disc/core/functional.hpp>
#include <disc/features/coverage.hpp>
#include <disc/features/patch_grid.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

namespace disc {

/// What happened to one mask during pooling.
enum class pool_status : std::uint8_t {
  ok = 0,            ///< pooled and L2-normalised
  no_pixels = 1,     ///< the mask covers no pixel: feature is all zeros, mean D is 0
  zero_weight = 2,   ///< D is 0 on every covered patch: fell back to coverage weights
  zero_feature = 3,  ///< the pooled vector is 0 and cannot be normalised: left all zeros
};

/// Per-mask pooling results in memory space M (the policy's).
template <memory_space M>
struct pooled_masks {
  buffer<float, M> features;              ///< count x channels, row-major, unit length if ok
  buffer<std::uint32_t, M> pixels;        ///< |M_k|: pixels in mask k
  buffer<float, M> mean_distinctiveness;  ///< mean over the mask's pixels of D (0 without D)
  buffer<pool_status, M> status;          ///< see pool_status
  std::uint32_t count = 0;                ///< masks
  std::uint32_t channels = 0;             ///< C
};

/// Options of pool_masks.
struct pooling_config {
  /// L2-normalise pooled features (cosine similarity is what every consumer computes).
  bool normalize = true;
};

namespace detail {

// A mask's pixels, and its D-weighted pixels and coverage, summed over its patches.
struct mask_sums {
  std::uint32_t pixels = 0;
  float d_pixels = 0, d_weight = 0;
  DISC_HD friend mask_sums operator+(mask_sums a, mask_sums b) {
    return {a.pixels + b.pixels, a.d_pixels + b.d_pixels, a.d_weight + b.d_weight};
  }
};

// Coverage entry e's terms of mask_sums (D empty: pixels only).
struct mask_sum_terms {
  view<const std::uint32_t> patch, pixels;
  view<const float> coverage, d;
  DISC_HD mask_sums operator()(std::size_t e) const {
    if (d.empty()) return {pixels[e], 0.0f, 0.0f};
    const float dq = d[patch[e]];
    return {pixels[e], static_cast<float>(pixels[e]) * dq, coverage[e] * dq};
  }
};

// Writes mask k's pixel count, mean D and status from its mask_sums.
struct write_mask_stats {
  view<const mask_sums> sv;
  view<std::uint32_t> pixels;
  view<float> mean_d;
  view<pool_status> status;
  bool has_d;
  DISC_HD void operator()(std::size_t k) const {
    const mask_sums s = sv[k];
    pixels[k] = s.pixels;
    mean_d[k] = s.pixels > 0 ? s.d_pixels / static_cast<float>(s.pixels) : 0.0f;
    status[k] = s.pixels == 0                     ? pool_status::no_pixels
                : (has_d && !(s.d_weight > 0.0f)) ? pool_status::zero_weight
                                                  : pool_status::ok;
  }
};

// Per mask: |M|, the mean of D over its pixels, and whether D-weighting is possible.
template <execution_policy P, memory_space M>
void pool_mask_stats(const P& policy, const mask_coverage<M>& cov, view<const float> d,
                     pooled_masks<M>& out) {
  buffer<mask_sums, M> sums(policy, cov.count);
  reduce_segments(policy, cov.offsets.view(),
                  mask_sum_terms{cov.patch.view(), cov.pixels.view(), cov.coverage.view(), d},
                  sums.view());
  for_each_index(policy, cov.count,
                 write_mask_stats{sums.view(), out.pixels.view(), out.mean_distinctiveness.view(),
                                  out.status.view(), !d.empty()});
}

// Column c < channels of coverage entry e = (patch q of mask k): w * f_qc; column `channels`:
// w, the weight cov_kq * D_q, or cov_kq alone without D or where mask k's D-weights sum to 0
// (its status says which).
template <class T>
struct weighted_feature_term {
  view<const std::uint32_t> patch;
  view<const float> covv;
  view<const pool_status> status;
  view<const float> d;
  view<const T> f;
  std::size_t channels;
  DISC_HD float operator()(std::size_t k, std::size_t e, std::size_t c) const {
    const bool use_d = !d.empty() && status[k] == pool_status::ok;
    const float w = use_d ? covv[e] * d[patch[e]] : covv[e];
    return c < channels ? w * to_float(f[std::size_t{patch[e]} * channels + c]) : w;
  }
};

// feat[k * channels + c] = mask k's weighted sum of channel c over its weight (0 without weight).
struct divide_by_weight {
  chunk_sums_ref sums;  // channels + 1 columns, the weight last
  std::size_t channels;
  view<float> feat;
  DISC_HD void operator()(std::size_t i) const {
    const std::size_t k = i / channels, c = i % channels;
    const float weight = sums.total(k, channels);
    feat[i] = weight > 0.0f ? sums.total(k, c) / weight : 0.0f;
  }
};

// The weighted mean of each channel over each mask's patches, from chunked sums (a mask that
// covers most of the grid no longer runs on a few long threads): neighbouring threads read
// neighbouring channels of a patch.
template <execution_policy P, feature_scalar T, memory_space M>
void pool_weighted_sums(const P& policy, const mask_coverage<M>& cov, view<const T> f,
                        std::size_t channels, view<const float> d, pooled_masks<M>& out) {
  const auto sums = chunked_partial_sums(
      policy, csr_bounds{cov.offsets.view()}, cov.count, cov.entries, channels + 1,
      weighted_feature_term<T>{cov.patch.view(), cov.coverage.view(), out.status.view(), d, f,
                               channels});
  for_each_index(policy, std::size_t{cov.count} * channels,
                 divide_by_weight{ref(sums), channels, out.features.view()});
}

// Marks mask k zero_feature when it has pixels but its pooled feature has zero length sqv[k].
struct mark_zero_feature {
  view<const float> sqv;
  view<pool_status> status;
  DISC_HD void operator()(std::size_t k) const {
    if (status[k] != pool_status::no_pixels && !(sqv[k] > 0.0f))
      status[k] = pool_status::zero_feature;
  }
};

// Divides element i = k * channels + c by mask k's feature length, for masks that pooled.
struct scale_to_unit_length {
  view<const float> sqv;
  view<const pool_status> status;
  view<float> feat;
  std::size_t channels;
  DISC_HD void operator()(std::size_t i) const {
    const std::size_t k = i / channels;
    if (status[k] == pool_status::ok || status[k] == pool_status::zero_weight)
      feat[i] *= 1.0f / sqrtf(sqv[k]);
  }
};

template <execution_policy P, memory_space M>
void normalize_pooled(const P& policy, pooled_masks<M>& out) {
  const std::size_t channels = out.channels;
  buffer<float, M> sq(policy, out.count);
  reduce_rows(policy, channels, square_of<float>{out.features.view()}, sq.view());
  for_each_index(policy, out.count, mark_zero_feature{sq.view(), out.status.view()});
  for_each_index(policy, std::size_t{out.count} * channels,
                 scale_to_unit_length{sq.view(), out.status.view(), out.features.view(), channels});
}

}  // namespace detail

/// Pools `grid` over precomputed coverage: D-weighted when `d` (rows * cols values, e.g. from
/// disc::distinctiveness) is given, coverage-weighted when `d` is empty. All views in the policy's
/// memory. Throws `disc::error` ("disc::pool_masks: ...") on an invalid grid, a `d` of the wrong
/// size, or coverage computed for a different grid. Blocks.
template <execution_policy P, feature_scalar T>
pooled_masks<memory_space_t<P>> pool_masks(const P& policy, const patch_grid<T>& grid,
                                           const mask_coverage<memory_space_t<P>>& cov,
                                           view<const float> d = {},
                                           const pooling_config& config = {}) {
  constexpr const char* where = "disc::pool_masks";
  validate(policy, grid, where);
  // The pooling kernels index the grid and d by the coverage's patch indices: coverage of a
  // finer grid would read past both.
  const auto patches = static_cast<std::uint32_t>(grid.patch_count());
  require(cov.entries <= cov.patch.size(), where, "coverage holds fewer entries than it claims");
  const std::size_t foreign =
      count_if(policy, view<const std::uint32_t>(cov.patch.view()).first(cov.entries),
               is_at_least<std::uint32_t>{patches});
  require(foreign == 0, where,
          std::to_string(foreign) + " coverage entries name patches outside the grid's "
              + std::to_string(patches) + " (coverage of another grid?)");
  return pool_masks(policy, unchecked, grid, cov, d, config);
}

/// pool_masks without the scans of the grid's values and the coverage's patches (see
/// disc::unchecked_t): for coverage computed from this grid's layout.
template <execution_policy P, feature_scalar T>
pooled_masks<memory_space_t<P>> pool_masks(const P& policy, unchecked_t, const patch_grid<T>& grid,
                                           const mask_coverage<memory_space_t<P>>& cov,
                                           view<const float> d = {},
                                           const pooling_config& config = {}) {
  constexpr const char* where = "disc::pool_masks";
  validate(policy, unchecked, grid, where);
  require(d.empty() || d.size() == grid.patch_count(), where,
          "d has " + std::to_string(d.size()) + " values but the grid has "
              + std::to_string(grid.patch_count()) + " patches");
  detail::require_accessible(policy, d, where, "d");
  require(cov.offsets.size() == std::size_t{cov.count} + 1, where, "coverage has no offsets");
  require(cov.entries <= cov.patch.size() && cov.entries <= cov.pixels.size()
              && cov.entries <= cov.coverage.size(),
          where, "coverage holds fewer entries than it claims");
  using M = memory_space_t<P>;
  pooled_masks<M> out;
  out.count = cov.count;
  out.channels = grid.channels;
  out.features = buffer<float, M>(policy, std::size_t{cov.count} * grid.channels);
  out.pixels = buffer<std::uint32_t, M>(policy, cov.count);
  out.mean_distinctiveness = buffer<float, M>(policy, cov.count);
  out.status = buffer<pool_status, M>(policy, cov.count);
  if (cov.count == 0) return out;
  detail::pool_mask_stats(policy, cov, d, out);
  detail::pool_weighted_sums(policy, cov, grid.features, grid.channels, d, out);
  if (config.normalize) detail::normalize_pooled(policy, out);
  return out;
}

/// Coverage and pooling in one call: `compute_coverage(policy, grid.layout(), masks)` then
/// `pool_masks`. Errors as theirs ("disc::mask_coverage: ..." for mask problems).
template <execution_policy P, feature_scalar T>
pooled_masks<memory_space_t<P>> pool_masks(const P& policy, const patch_grid<T>& grid,
                                           const mask_set& masks, view<const float> d = {},
                                           const pooling_config& config = {}) {
  return pool_masks(policy, grid, compute_coverage(policy, grid.layout(), masks), d, config);
}

/// pool_masks of `masks`, unchecked (see disc::unchecked_t).
template <execution_policy P, feature_scalar T>
pooled_masks<memory_space_t<P>> pool_masks(const P& policy, unchecked_t, const patch_grid<T>& grid,
                                           const mask_set& masks, view<const float> d = {},
                                           const pooling_config& config = {}) {
  return pool_masks(policy, unchecked, grid,
                    compute_coverage(policy, unchecked, grid.layout(), masks), d, config);
}

}  // namespace disc

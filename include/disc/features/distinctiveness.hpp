// The distinctiveness map D of a patch grid (DISC paper, eq. 1):
//   D_ij = ||f_ij - mean f|| / (mean_ij ||f_ij - mean f|| + eps),
// large on patches that stand out from the frame's average (texture, object parts) and small on
// homogeneous background, so that mask pooling is not dominated by flat surfaces.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/detail/checks.hpp>
#include <disc/core/detail/segmented_reduce.hpp>
#include <disc/core/numeric.hpp>
#include <disc/features/patch_grid.hpp>

#include <cmath>
#include <cstddef>

namespace disc {

/// Constants of the distinctiveness map.
struct distinctiveness_config {
  /// Keeps D finite on a constant grid (where every residual is 0 and D is 0 everywhere).
  float epsilon = 1e-6f;
};

namespace detail {
/// f[p][c] as float: the term of the channel sums.
template <class T>
struct grid_value {
  view<const T> f;
  std::size_t channels;
  DISC_HD float operator()(std::size_t, std::size_t p, std::size_t c) const {
    return to_float(f[p * channels + c]);
  }
};

/// mean[c] = the total of channel c over the patch count.
struct write_channel_mean {
  chunk_sums_ref sums;
  float patches;
  view<float> mean;
  DISC_HD void operator()(std::size_t c) const { mean[c] = sums.total(0, c) / patches; }
};

/// mean[c] = average over patches of f[p][c], summed in chunks of patches (chunked_partial_sums:
/// thousands of short threads, where one thread per channel walked every patch); threads of a
/// warp read neighbouring channels of one patch (coalesced).
template <execution_policy P, feature_scalar T>
void channel_means(const P& policy, view<const T> f, std::size_t patches, view<float> mean) {
  const std::size_t channels = mean.size();
  const auto sums = chunked_partial_sums(policy, row_bounds{patches}, 1, patches, channels,
                                         grid_value<T>{f, channels});
  for_each_index(policy, channels,
                 write_channel_mean{ref(sums), static_cast<float>(patches), mean});
}

/// (f_pc - mean_c)^2 of element i = p * channels + c of the grid.
template <class T>
struct squared_residual {
  view<const T> f;
  view<const float> mean;
  std::size_t channels;
  DISC_HD float operator()(std::size_t i) const {
    const float r = to_float(f[i]) - mean[i % channels];
    return r * r;
  }
};

/// sqrtf(x): a residual's length from its square.
struct square_root {
  DISC_HD float operator()(float sq) const { return sqrtf(sq); }
};

/// x / (the mean of the n values summing to total[0] + epsilon); 0 when that scale is not
/// finite (a constant grid with epsilon = 0: every residual is 0, so D is 0, not 0/0).
struct scaled_by_mean {
  view<const float> total;
  float n, epsilon;
  DISC_HD float operator()(float x) const {
    const float scale = 1.0f / (total[0] / n + epsilon);
    return scale < INFINITY ? x * scale : 0.0f;
  }
};
}  // namespace detail

/// Writes D (rows * cols floats, row-major like the grid) to `out`, which must be in the policy's
/// memory space. Throws `disc::error` ("disc::distinctiveness: ...") when the grid is invalid (see
/// `validate`), when out.size() != rows * cols, or when epsilon is negative or not finite.
template <execution_policy P, feature_scalar T, viewable Out>
void distinctiveness(const P& policy, const patch_grid<T>& grid, Out&& out_arg,
                     const distinctiveness_config& config = {}) {
  validate(policy, grid, "disc::distinctiveness");
  distinctiveness(policy, unchecked, grid, out_arg, config);
}

/// distinctiveness without the scan of the grid's values (see disc::unchecked_t).
template <execution_policy P, feature_scalar T, viewable Out>
void distinctiveness(const P& policy, unchecked_t, const patch_grid<T>& grid, Out&& out_arg,
                     const distinctiveness_config& config = {}) {
  constexpr const char* where = "disc::distinctiveness";
  auto out = as_view(out_arg);
  validate(policy, unchecked, grid, where);
  require(config.epsilon >= 0.0f && std::isfinite(config.epsilon), where,
          "epsilon must be finite and >= 0");
  const std::size_t patches = grid.patch_count();
  const std::size_t channels = grid.channels;
  detail::require_equal_sizes(out.size(), patches, where, "out", "the grid's patches");
  detail::require_accessible(policy, out, where, "out");

  buffer<float, memory_space_t<P>> mean(policy, channels);
  detail::channel_means(policy, grid.features, patches, mean.view());
  detail::reduce_rows(policy, channels,
                      detail::squared_residual<T>{grid.features, mean.view(), channels}, out);
  transform(policy, out, out, detail::square_root{});
  // The total stays in the policy's memory: nothing here waits for the device.
  buffer<float, memory_space_t<P>> total(policy, 1);
  detail::reduce_range_into(policy, where, out.begin(), patches, 0.0f, plus{}, total.data());
  transform(policy, out, out,
            detail::scaled_by_mean{total.view(), static_cast<float>(patches), config.epsilon});
}

}  // namespace disc

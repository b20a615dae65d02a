// disc::patch_grid: a caller's dense patch features (CLIP, DINOv2, ...) and the image they cover.
//
// Pixel-to-patch mapping (used by pooling, coverage and upsampling alike): with an H x W image
// and an h_p x w_p grid, patch (i, j) covers the pixel rows [floor(i*H/h_p), floor((i+1)*H/h_p))
// and columns [floor(j*W/w_p), floor((j+1)*W/w_p)). These ranges partition the image exactly, so
// every pixel belongs to one patch, patches differ in size by at most one row/column when h_p does
// not divide H, and a coverage fraction is an exact pixel count over the patch's pixel count.
#pragma once

#include <disc/core/detail/accessible.hpp>
#include <disc/core/error.hpp>
#include <disc/core/execution.hpp>
#include <disc/core/numeric.hpp>
#include <disc/core/view.hpp>
#include <disc/features/half.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace disc {

/// The exact pixel-to-patch mapping of an h_p x w_p grid over an H x W image (see the file
/// comment). Trivially copyable; every member is DISC_HD.
struct patch_layout {
  std::uint32_t grid_rows = 0, grid_cols = 0;    ///< h_p, w_p
  std::uint32_t image_rows = 0, image_cols = 0;  ///< H, W

  DISC_HD constexpr std::size_t patch_count() const { return std::size_t{grid_rows} * grid_cols; }
  DISC_HD constexpr std::size_t pixel_count() const { return std::size_t{image_rows} * image_cols; }
  /// First pixel row of grid row i (i may be grid_rows: the end).
  DISC_HD constexpr std::uint32_t row_begin(std::uint32_t i) const {
    return static_cast<std::uint32_t>(std::uint64_t{i} * image_rows / grid_rows);
  }
  DISC_HD constexpr std::uint32_t col_begin(std::uint32_t j) const {
    return static_cast<std::uint32_t>(std::uint64_t{j} * image_cols / grid_cols);
  }
  /// The grid row holding pixel row y: the largest i with floor(i*H/h_p) <= y.
  DISC_HD constexpr std::uint32_t grid_row_of(std::uint32_t y) const {
    return static_cast<std::uint32_t>(((std::uint64_t{y} + 1) * grid_rows - 1) / image_rows);
  }
  DISC_HD constexpr std::uint32_t grid_col_of(std::uint32_t x) const {
    return static_cast<std::uint32_t>(((std::uint64_t{x} + 1) * grid_cols - 1) / image_cols);
  }
  /// Row-major patch index of the pixel with row-major index p.
  DISC_HD constexpr std::uint32_t patch_of_pixel(std::size_t p) const {
    const auto y = static_cast<std::uint32_t>(p / image_cols);
    const auto x = static_cast<std::uint32_t>(p % image_cols);
    return grid_row_of(y) * grid_cols + grid_col_of(x);
  }
  /// Number of pixels of patch q (row-major); 0 only when the grid is finer than the image.
  DISC_HD constexpr std::uint32_t patch_pixels(std::size_t q) const {
    const auto i = static_cast<std::uint32_t>(q / grid_cols);
    const auto j = static_cast<std::uint32_t>(q % grid_cols);
    return (row_begin(i + 1) - row_begin(i)) * (col_begin(j + 1) - col_begin(j));
  }
};

/// A non-owning h_p x w_p x C patch-feature grid (row-major: channel fastest) in the memory of
/// the policy that will read it, plus the image size it covers and the global image embedding
/// (C values, e.g. CLIP's pooled image token) in the same memory.
template <feature_scalar T>
struct patch_grid {
  view<const T> features;          ///< h_p * w_p * C values
  view<const T> global_embedding;  ///< C values; may be empty where no call needs it
  std::uint32_t rows = 0;          ///< h_p
  std::uint32_t cols = 0;          ///< w_p
  std::uint32_t channels = 0;      ///< C
  std::uint32_t image_rows = 0;    ///< H, the height of the image the grid covers
  std::uint32_t image_cols = 0;    ///< W

  [[nodiscard]] patch_layout layout() const { return {rows, cols, image_rows, image_cols}; }
  [[nodiscard]] std::size_t patch_count() const { return std::size_t{rows} * cols; }
};

namespace detail {

/// x[i] * x[i] (as float): the terms of a squared L2 norm.
template <feature_scalar T>
struct square_of {
  view<const T> x;
  DISC_HD float operator()(std::size_t i) const { return to_float(x[i]) * to_float(x[i]); }
};

/// 1 where v[i] is NaN or infinite, else 0: the terms of count_non_finite.
template <feature_scalar T>
struct is_non_finite_at {
  view<const T> v;
  DISC_HD std::size_t operator()(std::size_t i) const {
    const float x = to_float(v[i]);
    return (x - x == 0.0f) ? 0 : 1;  // false for NaN and +-inf, and immune to -ffast-math
  }
};

/// The number of non-finite values in `v`. Blocks.
template <execution_policy P, feature_scalar T>
std::size_t count_non_finite(const P& policy, view<const T> v) {
  return transform_reduce(policy, v.size(), is_non_finite_at<T>{v}, std::size_t{0});
}

/// Throws the error for `bad` non-finite values found in the array `name` (none: returns).
inline void require_none_non_finite(std::size_t bad, std::string_view where,
                                    std::string_view name) {
  if (bad != 0) {
    throw error(where, std::string(name) + " holds " + std::to_string(bad)
                           + " non-finite values (NaN or infinity)");
  }
}

template <execution_policy P, feature_scalar T>
void require_finite(const P& policy, view<const T> v, std::string_view where,
                    std::string_view name) {
  require_none_non_finite(count_non_finite(policy, v), where, name);
}

}  // namespace detail

/// Checks a grid for a call named `where`: nonzero sizes, `features` holding rows*cols*channels
/// values, an image at least one pixel in each direction, `global_embedding` holding `channels`
/// values when `need_global`, and every value finite. Throws `disc::error` naming `where` and the
/// problem. Blocks (the finiteness scan returns a count to the host).
template <execution_policy P, feature_scalar T>
void validate(const P& policy, const patch_grid<T>& grid, std::string_view where,
              bool need_global = false) {
  validate(policy, unchecked, grid, where, need_global);
  detail::require_finite(policy, grid.features, where, "features");
  if (need_global) detail::require_finite(policy, grid.global_embedding, where, "global_embedding");
}

/// validate without the finiteness scans (see disc::unchecked_t): shapes and memory only.
template <execution_policy P, feature_scalar T>
void validate(const P& policy, unchecked_t, const patch_grid<T>& grid, std::string_view where,
              bool need_global = false) {
  require(grid.channels > 0, where, "the grid has C = 0 channels");
  require(grid.rows > 0 && grid.cols > 0, where,
          "the grid has " + std::to_string(grid.rows) + " x " + std::to_string(grid.cols)
              + " patches; both must be > 0");
  require(grid.image_rows > 0 && grid.image_cols > 0, where,
          "the grid covers an empty image (" + std::to_string(grid.image_rows) + " x "
              + std::to_string(grid.image_cols) + ")");
  const std::size_t want = grid.patch_count() * grid.channels;
  require(grid.features.size() == want, where,
          "features has " + std::to_string(grid.features.size()) + " values but "
              + std::to_string(grid.rows) + " x " + std::to_string(grid.cols) + " x "
              + std::to_string(grid.channels) + " = " + std::to_string(want) + " were expected");
  detail::require_accessible(policy, grid.features, where, "features");
  if (need_global) {
    require(grid.global_embedding.size() == grid.channels, where,
            "global_embedding has " + std::to_string(grid.global_embedding.size())
                + " values but the grid has C = " + std::to_string(grid.channels));
    detail::require_accessible(policy, grid.global_embedding, where, "global_embedding");
  }
}

}  // namespace disc

// A dense map of how strongly each patch (or pixel) of a frame matches one text embedding, for
// inspection (the paper's heat-map figure): cos(f_ij, text), optionally times D_ij.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/detail/checks.hpp>
#include <disc/features/patch_grid.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

namespace disc {

/// How the patch map is resampled.
enum class upsampling : std::uint8_t {
  none,     ///< one value per patch (rows x cols)
  nearest,  ///< image size; each pixel takes its patch's value (the exact pixel-to-patch map)
  bilinear  ///< image size; patch values sit at patch centres ((j + 0.5) * W / w_p), pixels
            ///< at (x + 0.5), interpolated bilinearly and clamped at the borders
            ///< (align_corners = false)
};

namespace detail {
DISC_HD inline void bilinear_tap(float u, std::uint32_t n, std::uint32_t& i0, std::uint32_t& i1,
                                 float& t) {
  const float hi = static_cast<float>(n - 1);
  u = u < 0.0f ? 0.0f : (u > hi ? hi : u);
  i0 = static_cast<std::uint32_t>(u);
  i1 = i0 + 1 < n ? i0 + 1 : i0;
  t = u - static_cast<float>(i0);
}

/// Writes pixel p of the image-sized map from the patch map (nearest or bilinear).
struct upsample_pixel {
  patch_layout l;
  view<const float> patch;
  view<float> out;
  upsampling mode;
  DISC_HD void operator()(std::size_t p) const {
    if (mode == upsampling::nearest) {
      out[p] = patch[l.patch_of_pixel(p)];
      return;
    }
    const auto y = static_cast<float>(p / l.image_cols), x = static_cast<float>(p % l.image_cols);
    std::uint32_t r0, r1, c0, c1;
    float ty, tx;
    bilinear_tap((y + 0.5f) * l.grid_rows / l.image_rows - 0.5f, l.grid_rows, r0, r1, ty);
    bilinear_tap((x + 0.5f) * l.grid_cols / l.image_cols - 0.5f, l.grid_cols, c0, c1, tx);
    const auto at = [&](std::uint32_t r, std::uint32_t c) {
      return patch[r * l.grid_cols + c];
    };
    out[p] = (1 - ty) * ((1 - tx) * at(r0, c0) + tx * at(r0, c1))
             + ty * ((1 - tx) * at(r1, c0) + tx * at(r1, c1));
  }
};

template <execution_policy P>
void upsample(const P& policy, const patch_layout& l, view<const float> patch, view<float> out,
              upsampling mode) {
  for_each_index(policy, out.size(), upsample_pixel{l, patch, out, mode});
}

/// pm[q] = cos(f_q, text) (times d[q] when d is given), with t_inv = 1 / |text|.
template <class T>
struct patch_similarity {
  view<const T> f;
  view<const float> text, d;
  view<float> pm;
  std::size_t c;
  float t_inv;
  DISC_HD void operator()(std::size_t q) const {
    float dot = 0.0f, sq = 0.0f;
    for (std::size_t i = 0; i < c; ++i) {
      const float x = to_float(f[q * c + i]);
      dot += x * text[i];
      sq += x * x;
    }
    const float cosine = sq > 0.0f ? dot * t_inv / sqrtf(sq) : 0.0f;
    pm[q] = d.empty() ? cosine : cosine * d[q];
  }
};
}  // namespace detail

/// Writes cos(f_ij, text) (times d_ij when `d` is given: rows * cols values, e.g. from
/// disc::distinctiveness) to `out`: rows * cols values with upsampling::none, image_rows *
/// image_cols otherwise. All views in the policy's memory; a zero patch scores 0. Throws
/// `disc::error` ("disc::similarity_map: ...") on an invalid grid, text not of C finite values
/// with nonzero length, or wrong d / out sizes. Blocks.
template <execution_policy P, feature_scalar T, viewable Text, viewable Out>
void similarity_map(const P& policy, const patch_grid<T>& grid, Text&& text_arg, Out&& out_arg,
                    view<const float> d = {}, upsampling mode = upsampling::bilinear) {
  constexpr const char* where = "disc::similarity_map";
  auto text = view<const float>(as_view(text_arg));
  auto out = view<float>(as_view(out_arg));
  validate(policy, grid, where);
  detail::require_equal_sizes(text.size(), grid.channels, where, "text", "the grid's channels");
  detail::require_accessible(policy, text, where, "text");
  detail::require_finite(policy, text, where, "text");
  const std::size_t patches = grid.patch_count(), c = grid.channels;
  require(d.empty() || d.size() == patches, where, "d must be empty or hold rows * cols values");
  detail::require_accessible(policy, d, where, "d");
  const std::size_t want = mode == upsampling::none ? patches : grid.layout().pixel_count();
  detail::require_equal_sizes(out.size(), want, where, "out", "the map");
  detail::require_accessible(policy, out, where, "out");
  const float t_sq = transform_reduce(policy, c, detail::square_of<float>{text}, 0.0f);
  require(t_sq > 0.0f, where, "text has zero length");
  const float t_inv = 1.0f / std::sqrt(t_sq);
  buffer<float, memory_space_t<P>> tmp(policy, mode == upsampling::none ? 0 : patches);
  for_each_index(
      policy, patches,
      detail::patch_similarity<T>{grid.features, text, d,
                                  mode == upsampling::none ? out : tmp.view(), c, t_inv});
  if (mode != upsampling::none) detail::upsample(policy, grid.layout(), tmp.view(), out, mode);
}

}  // namespace disc

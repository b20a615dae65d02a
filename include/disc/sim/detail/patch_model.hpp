// The embedding tables and the per-patch mixing of the simulated CLIP-like and DINO-like
// feature grids (see disc/sim/models.hpp).
#pragma once

#include <disc/core/config.hpp>
#include <disc/features/patch_grid.hpp>
#include <disc/sim/detail/intersect.hpp>
#include <disc/sim/detail/random.hpp>
#include <disc/sim/detail/segmenter.hpp>

#include <cmath>
#include <cstdint>
#include <vector>

namespace disc::sim::detail {

/// A pseudo-random direction: C approximately normal components from (seed, key, c), scaled to
/// unit length. Host code; the same values on every platform.
inline std::vector<float> random_direction(std::uint64_t seed, std::uint64_t key, std::uint32_t c) {
  std::vector<float> v(c);
  double sq = 0;
  for (std::uint32_t k = 0; k < c; ++k) {
    v[k] = irwin_hall4(hash4(seed, key, k, 31));
    sq += double(v[k]) * v[k];
  }
  const float inv = static_cast<float>(1.0 / std::sqrt(sq > 0 ? sq : 1.0));
  for (float& x : v)
    x *= inv;
  return v;
}

/// a + s b, normalised.
inline std::vector<float> blend(const std::vector<float>& a, const std::vector<float>& b, float s) {
  std::vector<float> out(a.size());
  double sq = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    out[k] = a[k] + s * b[k];
    sq += double(out[k]) * out[k];
  }
  const float inv = static_cast<float>(1.0 / std::sqrt(sq > 0 ? sq : 1.0));
  for (float& x : out)
    x *= inv;
  return out;
}

struct mix_params {
  std::uint64_t seed = 0, frame = 0;
  std::uint32_t channels = 0;
  float view_noise = 0;  ///< norm of the per-view noise relative to a unit embedding
  float bleed = 0;       ///< weight moved towards uniform in patches of several instances
  patch_layout layout;
};

inline constexpr int max_patch_instances = 8;

/// The instances of one patch and their weights: the first 8 distinct ids met in row-major
/// order (pixels of further ids are ignored), weighted by pixel count, with `bleed` of the
/// weight moved towards uniform when there are several.
struct patch_mix {
  std::uint32_t ids[max_patch_instances] = {};
  float weights[max_patch_instances] = {};
  int count = 0;
};

DISC_HD inline patch_mix patch_weights(std::size_t q, const std::uint32_t* inst,
                                       const mix_params& p) {
  const patch_layout& L = p.layout;
  const auto i = static_cast<std::uint32_t>(q / L.grid_cols);
  const auto j = static_cast<std::uint32_t>(q % L.grid_cols);
  patch_mix m;
  std::uint32_t counts[max_patch_instances] = {};
  std::uint32_t total = 0;
  for (std::uint32_t y = L.row_begin(i); y < L.row_begin(i + 1); ++y)
    for (std::uint32_t x = L.col_begin(j); x < L.col_begin(j + 1); ++x) {
      const std::uint32_t id = inst[std::size_t{y} * L.image_cols + x];
      int k = 0;
      while (k < m.count && m.ids[k] != id)
        ++k;
      if (k == m.count) {
        if (m.count == max_patch_instances) continue;
        m.ids[m.count++] = id;
      }
      ++counts[k], ++total;
    }
  const float uniform = m.count > 0 ? div_rn(1.0f, static_cast<float>(m.count)) : 0.0f;
  for (int k = 0; k < m.count; ++k) {
    float w = div_rn(static_cast<float>(counts[k]), static_cast<float>(total));
    if (m.count > 1) w = add_rn(mul_rn(sub_rn(1.0f, p.bleed), w), mul_rn(p.bleed, uniform));
    m.weights[k] = w;
  }
  return m;
}

/// Channel c of patch q before normalisation: view noise plus the weighted table rows.
DISC_HD inline float mixed_value(const patch_mix& m, std::size_t q, std::uint32_t c,
                                 const float* table, const mix_params& p) {
  const float noise_scale = div_rn(p.view_noise, sqrt_rn(static_cast<float>(p.channels)));
  float v = mul_rn(noise_scale, irwin_hall4(hash4(p.seed, p.frame, q, c)));
  for (int k = 0; k < m.count; ++k)
    v = add_rn(v, mul_rn(m.weights[k], table[std::size_t{m.ids[k]} * p.channels + c]));
  return v;
}

/// Scales n values to unit length (all zero stays zero), summing in index order.
DISC_HD inline void normalise(float* f, std::uint32_t n) {
  float sq = 0;
  for (std::uint32_t c = 0; c < n; ++c)
    sq = add_rn(sq, mul_rn(f[c], f[c]));
  const float inv = sq > 0.0f ? div_rn(1.0f, sqrt_rn(sq)) : 0.0f;
  for (std::uint32_t c = 0; c < n; ++c)
    f[c] = mul_rn(f[c], inv);
}

}  // namespace disc::sim::detail

// disc::sim::add_sensor_noise: an RGB-D sensor model over a rendered depth image, one DISC_HD
// pass with a counter-based hash per (seed, frame, pixel), so both backends give identical images.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/detail/accessible.hpp>
#include <disc/geometry/camera.hpp>
#include <disc/sim/detail/intersect.hpp>
#include <disc/sim/detail/random.hpp>

#include <cmath>
#include <cstdint>
#include <string>

namespace disc::sim {

/// The sensor model, applied per pixel in this order: holes at depth edges, flying pixels,
/// random dropouts, depth-dependent noise, disparity quantisation, range limits. Defaults
/// resemble a structured-light sensor (Kinect v1 axial noise after Nguyen et al. 2012).
struct noise_config {
  std::uint64_t seed = 0;
  /// Axial noise: standard deviation sigma_base + sigma_quadratic * (z - sigma_offset)^2 metres,
  /// drawn from a sum of four uniforms (approximately normal, bounded at 3.46 sigma).
  float sigma_base = 0.0012f;
  float sigma_quadratic = 0.0019f;
  float sigma_offset = 0.4f;
  /// Quantisation of disparity fx * baseline / z to multiples of disparity_step pixels (0: off).
  float baseline = 0.075f;
  float disparity_step = 0.125f;
  /// A pixel is at a depth edge when a 4-neighbour's depth differs by more than edge_threshold
  /// times its own (a neighbour without depth always counts).
  float edge_threshold = 0.05f;
  float edge_hole_probability = 0.5f;     ///< edge pixels that lose their depth
  float flying_pixel_probability = 0.3f;  ///< kept edge pixels moved towards the far neighbour
  float dropout_probability = 0.002f;     ///< any pixel that loses its depth
  float min_depth = 0.3f;                 ///< shorter measurements become 0
  float max_depth = 10.0f;                ///< longer measurements become 0

  /// The largest |measured - true| depth the axial noise and the disparity quantisation can give
  /// a pixel of true depth z (metres) under focal length fx: a measurement of the surface. Edge
  /// holes and dropouts give 0 and flying pixels land anywhere between two surfaces, so a
  /// deviation above this bound marks a measurement of no surface (an artifact).
  [[nodiscard]] DISC_HD float surface_deviation_bound(float z, float fx) const {
    const float dz = z - sigma_offset;
    const float axial = 3.47f * (sigma_base + sigma_quadratic * dz * dz);
    const float zq = z + axial;  // quantisation grows with the depth it rounds
    const float quant = baseline > 0.0f ? zq * zq * disparity_step / (fx * baseline) : 0.0f;
    return axial + quant;
  }
};

namespace detail {

DISC_HD inline float noisy_depth(const float* clean, std::size_t i, int w, int h, float fx,
                                 const noise_config& c, std::uint64_t frame) {
  const float z0 = clean[i];
  if (!(z0 > 0.0f)) return 0.0f;
  const int u = static_cast<int>(i % static_cast<std::size_t>(w)),
            v = static_cast<int>(i / static_cast<std::size_t>(w));
  const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
  bool edge = false;
  float far_z = 0.0f, jump = 0.0f;
  for (int k = 0; k < 4; ++k) {
    const int uu = u + du[k], vv = v + dv[k];
    if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
    const float zn = clean[static_cast<std::size_t>(vv) * static_cast<std::size_t>(w)
                           + static_cast<std::size_t>(uu)];
    if (!(zn > 0.0f)) {
      edge = true;
      continue;
    }
    const float d = zn > z0 ? sub_rn(zn, z0) : sub_rn(z0, zn);
    if (d > mul_rn(c.edge_threshold, z0)) {
      edge = true;
      if (zn > z0 && d > jump) jump = d, far_z = zn;
    }
  }
  const std::uint64_t seed = c.seed;
  if (edge && unit_float(hash4(seed, frame, i, 0)) < c.edge_hole_probability) return 0.0f;
  float z = z0;
  if (edge && far_z > 0.0f && unit_float(hash4(seed, frame, i, 1)) < c.flying_pixel_probability)
    z = add_rn(z0, mul_rn(unit_float(hash4(seed, frame, i, 2)), sub_rn(far_z, z0)));
  if (unit_float(hash4(seed, frame, i, 3)) < c.dropout_probability) return 0.0f;
  const float dz = sub_rn(z, c.sigma_offset);
  const float sigma = add_rn(c.sigma_base, mul_rn(c.sigma_quadratic, mul_rn(dz, dz)));
  z = add_rn(z, mul_rn(sigma, irwin_hall4(hash4(seed, frame, i, 4))));
  if (c.disparity_step > 0.0f && z > 0.0f) {
    const float fb = mul_rn(fx, c.baseline);
    const float q = std::floor(add_rn(div_rn(div_rn(fb, z), c.disparity_step), 0.5f));
    z = q > 0.0f ? div_rn(fb, mul_rn(q, c.disparity_step)) : 0.0f;
  }
  return (z >= c.min_depth && z <= c.max_depth) ? z : 0.0f;
}

/// Writes out[i] = the noisy depth of pixel i of the w x h image `in` in frame `frame`.
struct write_noisy_depth {
  view<float> out;
  const float* in;
  int w, h;
  float fx;
  noise_config c;
  std::uint64_t frame;
  DISC_HD void operator()(std::size_t i) const { out[i] = noisy_depth(in, i, w, h, fx, c, frame); }
};

}  // namespace detail

/// Writes the noisy version of the depth image `clean` (metres, 0 = none, row-major
/// camera.width x camera.height) to `out`, for frame number `frame` of the sequence: a pure
/// function of (config, frame, clean), bit-identical on both backends. `out` must not overlap
/// `clean`. Throws disc::error for an invalid camera, sizes that differ from the image, overlapping
/// views, unreachable memory, negative or NaN parameters or probabilities above 1.
template <execution_policy P>
void add_sensor_noise(const P& policy, const pinhole_camera& camera, view<const float> clean,
                      view<float> out, const noise_config& config, std::uint64_t frame) {
  constexpr const char* where = "disc::sim::add_sensor_noise";
  validate(camera, where);
  const std::size_t n = camera.pixel_count();
  require(clean.size() == n && out.size() == n, where,
          "clean and out have " + std::to_string(clean.size()) + " and "
              + std::to_string(out.size()) + " values but the image has " + std::to_string(n)
              + " pixels");
  require(out.data() + n <= clean.data() || clean.data() + n <= out.data(), where,
          "out overlaps clean (the pass reads neighbours, so it cannot run in place)");
  const float params[] = {config.sigma_base,     config.sigma_quadratic, config.baseline,
                          config.disparity_step, config.edge_threshold,  config.min_depth};
  for (float p : params)
    require(std::isfinite(p) && p >= 0, where, "noise parameters must be finite and >= 0");
  require(std::isfinite(config.sigma_offset), where, "sigma_offset must be finite");
  require(!std::isnan(config.max_depth) && config.max_depth >= config.min_depth, where,
          "max_depth must be >= min_depth");
  for (float p :
       {config.edge_hole_probability, config.flying_pixel_probability, config.dropout_probability})
    require(p >= 0 && p <= 1, where, "probabilities must be in [0, 1]");
  require(config.disparity_step == 0 || config.baseline > 0, where,
          "disparity quantisation needs a positive baseline");
  disc::detail::require_accessible(policy, clean, where, "clean");
  disc::detail::require_accessible(policy, out, where, "out");
  for_each_index(policy, n,
                 detail::write_noisy_depth{out, clean.data(), camera.width, camera.height,
                                           camera.fx, config, frame});
}

/// add_sensor_noise into a fresh buffer.
template <execution_policy P>
buffer<float, memory_space_t<P>> add_sensor_noise(const P& policy, const pinhole_camera& camera,
                                                  view<const float> clean,
                                                  const noise_config& config, std::uint64_t frame) {
  validate(camera, "disc::sim::add_sensor_noise");
  buffer<float, memory_space_t<P>> out(policy, camera.pixel_count());
  add_sensor_noise(policy, camera, clean, out.view(), config, frame);
  return out;
}

}  // namespace disc::sim

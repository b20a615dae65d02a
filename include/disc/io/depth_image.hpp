// disc::io::read_depth_png and backproject: 16-bit depth images and their points.
//
// Kept small for tests and examples; the camera models proper belong to disc/geometry.
#pragma once

#include <disc/core/vec.hpp>
#include <disc/io/detail/text.hpp>
#include <disc/io/trajectory.hpp>

#include <stb/stb_image.h>
#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

namespace disc::io {

/// A depth image in metres, row-major: pixel (u, v) (column u, row v) is
/// `metres[v * width + u]`. 0 marks an invalid pixel.
struct depth_image {
  int width = 0;
  int height = 0;
  std::vector<float> metres;

  /// The depth at column u, row v (unchecked).
  [[nodiscard]] float at(int u, int v) const {
    return metres[static_cast<std::size_t>(v) * static_cast<std::size_t>(width)
                  + static_cast<std::size_t>(u)];
  }
};

/// Reads a single-channel 16-bit PNG (through stb_image; link libstb) as metres = value / scale:
/// scale 6553.5 for Replica, 1000 for 7-Scenes and TUM-style millimetres. Pixels of value 0, and
/// of value `invalid` when it is non-zero (65535 in 7-Scenes), read as 0, the invalid depth.
/// Throws disc::error naming the file for a missing or undecodable file, an 8-bit or
/// multi-channel image, or a scale that is not positive and finite.
inline depth_image read_depth_png(const std::filesystem::path& file, float scale,
                                  std::uint16_t invalid = 0) {
  const detail::source src{"disc::io::read_depth_png", file};
  if (!(std::isfinite(scale) && scale > 0)) {
    src.fail("depth scale must be positive and finite, got " + std::to_string(scale));
  }
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) src.fail("no such file");
  const std::string name = file.string();
  int width = 0, height = 0, channels = 0;
  if (stbi_info(name.c_str(), &width, &height, &channels) == 0) {
    src.fail(std::string("cannot decode the image: ") + stbi_failure_reason());
  }
  if (stbi_is_16_bit(name.c_str()) == 0) src.fail("not a 16-bit image; depth PNGs are 16-bit");
  if (channels != 1) {
    src.fail("has " + std::to_string(channels) + " channels; depth PNGs have one");
  }
  const auto free_image = [](stbi_us* p) {
    stbi_image_free(p);
  };
  std::unique_ptr<stbi_us, decltype(free_image)> pixels(
      stbi_load_16(name.c_str(), &width, &height, &channels, 1), free_image);
  if (!pixels) src.fail(std::string("cannot decode the image: ") + stbi_failure_reason());
  depth_image image{width, height, {}};
  const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  image.metres.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint16_t value = pixels.get()[i];
    image.metres[i] = value == 0 || value == invalid ? 0.0f : static_cast<float>(value) / scale;
  }
  return image;
}

/// The world points of the valid pixels of `depth` (depth > 0 and finite), in row-major pixel
/// order, for a pinhole camera (fx, fy, cx, cy in pixels, pixel centres at integer coordinates):
/// camera point (x, y, z) = ((u - cx) z / fx, (v - cy) z / fy, z), then world = camera_to_world *
/// (x, y, z, 1) with the row-major matrix (its last row is ignored). Throws disc::error for
/// focal lengths that are not positive and finite, or a non-finite centre or pose.
inline std::vector<vec3f> backproject(const depth_image& depth, float fx, float fy, float cx,
                                      float cy,
                                      const pose_matrix& camera_to_world = identity_pose) {
  constexpr const char* where = "disc::io::backproject";
  require(std::isfinite(fx) && std::isfinite(fy) && fx > 0 && fy > 0, where,
          "focal lengths must be positive and finite");
  require(std::isfinite(cx) && std::isfinite(cy), where, "principal point must be finite");
  for (float m : camera_to_world)
    require(std::isfinite(m), where, "pose must be finite");
  require(depth.metres.size()
              == static_cast<std::size_t>(depth.width) * static_cast<std::size_t>(depth.height),
          where, "depth image holds width * height values");
  const pose_matrix& m = camera_to_world;
  std::vector<vec3f> points;
  points.reserve(depth.metres.size());
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      const float z = depth.at(u, v);
      if (!(z > 0) || !std::isfinite(z)) continue;
      const float x = (static_cast<float>(u) - cx) * z / fx;
      const float y = (static_cast<float>(v) - cy) * z / fy;
      points.push_back({m[0] * x + m[1] * y + m[2] * z + m[3],
                        m[4] * x + m[5] * y + m[6] * z + m[7],
                        m[8] * x + m[9] * y + m[10] * z + m[11]});
    }
  }
  return points;
}

/// backproject with an Eigen camera-to-world matrix.
inline std::vector<vec3f> backproject(const depth_image& depth, float fx, float fy, float cx,
                                      float cy, const Eigen::Matrix4f& camera_to_world) {
  pose_matrix m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      m[static_cast<std::size_t>(4 * r + c)] = camera_to_world(r, c);
  return backproject(depth, fx, fy, cx, cy, m);
}

}  // namespace disc::io

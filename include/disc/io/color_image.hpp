// disc::io::read_color_image and write_color_png: 8-bit RGB images (JPEG, PNG) through stb_image
// and stb_image_write (Debian's libstb-dev; link libstb, which holds both implementations).
#pragma once

#include <disc/core/error.hpp>
#include <disc/io/detail/text.hpp>

#include <stb/stb_image.h>
#include <stb/stb_image_write.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

namespace disc::io {

/// An 8-bit RGB image, row-major and interleaved: the channels of pixel (u, v) (column u, row v)
/// start at `rgb[(v * width + u) * 3]`.
struct color_image {
  int width = 0;
  int height = 0;
  int channels = 3;  ///< always 3 (R, G, B)
  std::vector<std::uint8_t> rgb;

  /// Channel c (0 = R, 1 = G, 2 = B) of the pixel at column u, row v (unchecked).
  [[nodiscard]] std::uint8_t at(int u, int v, int c) const {
    return rgb[(static_cast<std::size_t>(v) * static_cast<std::size_t>(width)
                + static_cast<std::size_t>(u))
                   * 3
               + static_cast<std::size_t>(c)];
  }
};

/// Reads a JPEG or PNG (or any other format stb_image decodes: BMP, TGA, GIF's first frame...)
/// as 8-bit RGB: grey images are replicated into the three channels, an alpha channel is
/// dropped, 16-bit PNGs are reduced to 8 bits. Throws disc::error
/// ("disc::io::read_color_image: <file>: ...") for a missing file, a directory, or a file stb
/// cannot decode (truncated, corrupt, or not an image).
inline color_image read_color_image(const std::filesystem::path& file) {
  const detail::source src{"disc::io::read_color_image", file};
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) src.fail("no such file");
  if (!std::filesystem::is_regular_file(file, ec)) src.fail("not a regular file");
  const std::string name = file.string();
  int width = 0, height = 0, channels = 0;
  if (stbi_info(name.c_str(), &width, &height, &channels) == 0) {
    src.fail(std::string("cannot decode the image: ") + stbi_failure_reason());
  }
  const auto free_image = [](stbi_uc* p) {
    stbi_image_free(p);
  };
  std::unique_ptr<stbi_uc, decltype(free_image)> pixels(
      stbi_load(name.c_str(), &width, &height, &channels, 3), free_image);
  if (!pixels) src.fail(std::string("cannot decode the image: ") + stbi_failure_reason());
  const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3;
  return {width, height, 3, std::vector<std::uint8_t>(pixels.get(), pixels.get() + n)};
}

/// Writes `image` as an 8-bit RGB PNG (lossless, so read_color_image gives it back exactly).
/// Throws disc::error ("disc::io::write_color_png: ...") for a size that is not positive, a
/// channel count other than 3, a byte count that is not width * height * 3, or a failed write.
inline void write_color_png(const std::filesystem::path& path, const color_image& image) {
  constexpr const char* where = "disc::io::write_color_png";
  require(image.width > 0 && image.height > 0, where,
          path.string() + ": image size must be positive, got " + std::to_string(image.width)
              + " x " + std::to_string(image.height));
  require(image.channels == 3, where,
          path.string() + ": " + std::to_string(image.channels) + " channels; 3 are written");
  const std::size_t n =
      static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height) * 3;
  require(image.rgb.size() == n, where,
          path.string() + ": " + std::to_string(image.rgb.size()) + " bytes for a "
              + std::to_string(image.width) + " x " + std::to_string(image.height) + " RGB image ("
              + std::to_string(n) + " expected)");
  const int ok = stbi_write_png(path.string().c_str(), image.width, image.height, 3,
                                image.rgb.data(), image.width * 3);
  require(ok != 0, where, path.string() + ": write failed");
}

/// Writes `image` as a baseline JPEG of `quality` in [1, 100] (lossy: tests of JPEG decoding
/// compare with tolerance). Throws as write_color_png does, and for a quality out of range.
inline void write_color_jpg(const std::filesystem::path& path, const color_image& image,
                            int quality = 95) {
  constexpr const char* where = "disc::io::write_color_jpg";
  require(quality >= 1 && quality <= 100, where,
          path.string() + ": quality must be in [1, 100], got " + std::to_string(quality));
  require(image.width > 0 && image.height > 0 && image.channels == 3
              && image.rgb.size()
                     == static_cast<std::size_t>(image.width)
                            * static_cast<std::size_t>(image.height) * 3,
          where, path.string() + ": not a well-formed RGB image");
  const int ok = stbi_write_jpg(path.string().c_str(), image.width, image.height, 3,
                                image.rgb.data(), quality);
  require(ok != 0, where, path.string() + ": write failed");
}

}  // namespace disc::io

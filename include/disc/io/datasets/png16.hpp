// disc::io::read_png16 and write_png16: single-channel 16-bit PNGs as raw integers (depth in
// sensor units, instance label images). Decoding goes through stb_image (link libstb); stb's
// writer only emits 8-bit PNGs, so the writer here frames the samples itself in uncompressed
// (stored) deflate blocks, which every PNG decoder reads.
#pragma once

#include <disc/core/error.hpp>
#include <disc/io/detail/atomic_write.hpp>
#include <disc/io/detail/text.hpp>

#include <stb/stb_image.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <span>
#include <string>
#include <system_error>
#include <vector>

namespace disc::io {

/// A single-channel image of 16-bit integers, row-major: pixel (u, v) is
/// `values[v * width + u]`.
struct gray16_image {
  int width = 0;
  int height = 0;
  std::vector<std::uint16_t> values;

  /// The value at column u, row v (unchecked).
  [[nodiscard]] std::uint16_t at(int u, int v) const {
    return values[static_cast<std::size_t>(v) * static_cast<std::size_t>(width)
                  + static_cast<std::size_t>(u)];
  }
};

/// Reads a single-channel PNG as 16-bit integers, unscaled. An 8-bit image is an error unless
/// `accept_8bit` is set, when its values 0..255 are widened as they are (not multiplied by 257).
/// Throws disc::error ("<where>: <file>: ...") for a missing or undecodable file, a
/// multi-channel image, or an 8-bit one when it is not accepted.
inline gray16_image read_png16(const std::filesystem::path& file, bool accept_8bit = false,
                               std::string_view where = "disc::io::read_png16") {
  const detail::source src{where, file};
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) src.fail("no such file");
  const std::string name = file.string();
  int width = 0, height = 0, channels = 0;
  if (stbi_info(name.c_str(), &width, &height, &channels) == 0) {
    src.fail(std::string("cannot decode the image: ") + stbi_failure_reason());
  }
  if (channels != 1) {
    src.fail("has " + std::to_string(channels) + " channels; a single-channel image is expected");
  }
  const bool wide = stbi_is_16_bit(name.c_str()) != 0;
  if (!wide && !accept_8bit) src.fail("not a 16-bit image");
  gray16_image out{width, height, {}};
  const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  const auto free_image = [](void* p) {
    stbi_image_free(p);
  };
  std::unique_ptr<void, decltype(free_image)> pixels(
      wide ? static_cast<void*>(stbi_load_16(name.c_str(), &width, &height, &channels, 1))
           : static_cast<void*>(stbi_load(name.c_str(), &width, &height, &channels, 1)),
      free_image);
  if (!pixels) src.fail(std::string("cannot decode the image: ") + stbi_failure_reason());
  out.values.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    out.values[i] = wide ? static_cast<const std::uint16_t*>(pixels.get())[i]
                         : static_cast<const std::uint8_t*>(pixels.get())[i];
  }
  return out;
}

namespace detail {

/// CRC-32 (ISO 3309, as PNG chunks use) of `bytes`, continuing from `crc`.
inline std::uint32_t png_crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t n = 0; n < 256; ++n) {
      std::uint32_t c = n;
      for (int k = 0; k < 8; ++k)
        c = (c & 1u) != 0 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[n] = c;
    }
    return t;
  }();
  crc = ~crc;
  for (std::uint8_t b : bytes)
    crc = table[(crc ^ b) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

inline void put_be32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8)
    out.push_back(static_cast<std::uint8_t>(v >> s));
}

/// Appends a PNG chunk (length, type, data, CRC over type and data).
inline void png_chunk(std::vector<std::uint8_t>& out, const char (&type)[5],
                      std::span<const std::uint8_t> data) {
  put_be32(out, static_cast<std::uint32_t>(data.size()));
  const std::size_t start = out.size();
  out.insert(out.end(), type, type + 4);
  out.insert(out.end(), data.begin(), data.end());
  put_be32(out, png_crc32({out.data() + start, out.size() - start}));
}

/// A zlib stream of `raw` in stored deflate blocks (at most 65535 bytes each).
inline std::vector<std::uint8_t> zlib_stored(std::span<const std::uint8_t> raw) {
  std::vector<std::uint8_t> z{0x78, 0x01};
  std::size_t pos = 0;
  do {
    const std::size_t len = std::min<std::size_t>(raw.size() - pos, 65535);
    const bool last = pos + len == raw.size();
    z.push_back(last ? 1 : 0);
    z.push_back(static_cast<std::uint8_t>(len & 0xFFu));
    z.push_back(static_cast<std::uint8_t>(len >> 8));
    z.push_back(static_cast<std::uint8_t>(~len & 0xFFu));
    z.push_back(static_cast<std::uint8_t>((~len >> 8) & 0xFFu));
    z.insert(z.end(), raw.begin() + static_cast<std::ptrdiff_t>(pos),
             raw.begin() + static_cast<std::ptrdiff_t>(pos + len));
    pos += len;
  } while (pos < raw.size());
  std::uint32_t a = 1, b = 0;  // Adler-32
  for (std::uint8_t c : raw) {
    a = (a + c) % 65521u;
    b = (b + a) % 65521u;
  }
  put_be32(z, (b << 16) | a);
  return z;
}

}  // namespace detail

/// Writes `values` (row-major, width * height of them) as a single-channel 16-bit PNG, through
/// `path.tmp` renamed over `path`. Throws disc::error ("disc::io::write_png16: ...") for a
/// size that is not positive, a value count that is not width * height, or a failed write.
inline void write_png16(const std::filesystem::path& path, int width, int height,
                        std::span<const std::uint16_t> values) {
  constexpr const char* where = "disc::io::write_png16";
  require(width > 0 && height > 0, where,
          path.string() + ": image size must be positive, got " + std::to_string(width) + " x "
              + std::to_string(height));
  const std::size_t w = static_cast<std::size_t>(width), h = static_cast<std::size_t>(height);
  require(values.size() == w * h, where,
          path.string() + ": " + std::to_string(values.size()) + " values for a "
              + std::to_string(width) + " x " + std::to_string(height) + " image");
  std::vector<std::uint8_t> raw;  // filter type 0 per row, then big-endian samples
  raw.reserve(h * (1 + 2 * w));
  for (std::size_t y = 0; y < h; ++y) {
    raw.push_back(0);
    for (std::size_t x = 0; x < w; ++x) {
      raw.push_back(static_cast<std::uint8_t>(values[y * w + x] >> 8));
      raw.push_back(static_cast<std::uint8_t>(values[y * w + x] & 0xFFu));
    }
  }
  std::vector<std::uint8_t> png{0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  std::vector<std::uint8_t> ihdr;
  detail::put_be32(ihdr, static_cast<std::uint32_t>(width));
  detail::put_be32(ihdr, static_cast<std::uint32_t>(height));
  ihdr.insert(ihdr.end(), {16, 0, 0, 0, 0});  // bit depth 16, grey, deflate, no filter/interlace
  detail::png_chunk(png, "IHDR", ihdr);
  detail::png_chunk(png, "IDAT", detail::zlib_stored(raw));
  detail::png_chunk(png, "IEND", {});
  detail::write_atomically(path, where, [&](std::ofstream& out) {
    out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  });
}

}  // namespace disc::io

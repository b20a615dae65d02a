// disc::io::read_color_image / write_color_png / write_color_jpg and the 16-bit PNG reader and
// writer, on generated images and the real Replica and 7-Scenes colour frames.
#include "../support/test_support.hpp"

#include <disc/io/color_image.hpp>
#include <disc/io/datasets/png16.hpp>
#include <disc/io/depth_image.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace io_color_image_test {

inline disc::io::color_image random_image(int w, int h, std::uint64_t seed) {
  disc::io::color_image img{w, h, 3,
                            std::vector<std::uint8_t>(static_cast<std::size_t>(w * h * 3))};
  const auto v = disc_test::random_integers<unsigned>(img.rgb.size(), seed, 0, 255);
  for (std::size_t i = 0; i < v.size(); ++i)
    img.rgb[i] = static_cast<std::uint8_t>(v[i]);
  return img;
}

inline std::string file_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

inline void put_bytes(const std::filesystem::path& p, const std::string& s) {
  std::ofstream(p, std::ios::binary) << s;
}

TEST_CASE("color PNG round trips exactly at adversarial sizes", "[io][color]") {
  disc_test::temp_dir dir("disc_io_color_");
  for (auto [w, h] : std::vector<std::pair<int, int>>{{1, 1}, {1, 7}, {7, 1}, {33, 17}, {640, 3}}) {
    const auto img = random_image(w, h, static_cast<std::uint64_t>(w * 1000 + h));
    const auto p = dir.path / "c.png";
    disc::io::write_color_png(p, img);
    const auto back = disc::io::read_color_image(p);
    REQUIRE(back.width == w);
    REQUIRE(back.height == h);
    REQUIRE(back.channels == 3);
    REQUIRE(back.rgb == img.rgb);
    REQUIRE(back.at(w - 1, h - 1, 2) == img.rgb.back());
  }
}

TEST_CASE("color reader expands grey and drops alpha", "[io][color]") {
  disc_test::temp_dir dir("disc_io_color_");
  const std::vector<std::uint8_t> grey{0, 10, 200, 255, 7, 99};
  REQUIRE(stbi_write_png((dir.path / "g.png").string().c_str(), 3, 2, 1, grey.data(), 3) != 0);
  const auto g = disc::io::read_color_image(dir.path / "g.png");
  REQUIRE(g.width == 3);
  REQUIRE(g.height == 2);
  for (std::size_t i = 0; i < grey.size(); ++i)
    for (int c = 0; c < 3; ++c)
      REQUIRE(g.rgb[3 * i + static_cast<std::size_t>(c)] == grey[i]);
  const std::vector<std::uint8_t> rgba{1, 2, 3, 0, 4, 5, 6, 255};
  REQUIRE(stbi_write_png((dir.path / "a.png").string().c_str(), 2, 1, 4, rgba.data(), 8) != 0);
  const auto a = disc::io::read_color_image(dir.path / "a.png");
  REQUIRE(a.rgb == std::vector<std::uint8_t>{1, 2, 3, 4, 5, 6});
}

TEST_CASE("color JPEG of flat colour blocks decodes within JPEG's error", "[io][color]") {
  disc_test::temp_dir dir("disc_io_color_");
  // 16 x 16 blocks of constant colour (aligned to JPEG's 8 x 8 and 2x chroma subsampling),
  // so the lossy round trip stays within a few levels.
  disc::io::color_image img{64, 32, 3, std::vector<std::uint8_t>(64 * 32 * 3)};
  for (int v = 0; v < 32; ++v)
    for (int u = 0; u < 64; ++u)
      for (int c = 0; c < 3; ++c)
        img.rgb[static_cast<std::size_t>((v * 64 + u) * 3 + c)] =
            static_cast<std::uint8_t>(40 + 50 * ((u / 16 + v / 16 + c) % 4));
  disc::io::write_color_jpg(dir.path / "b.jpg", img, 100);
  const auto back = disc::io::read_color_image(dir.path / "b.jpg");
  REQUIRE(back.width == 64);
  REQUIRE(back.height == 32);
  int worst = 0;
  for (int v = 0; v < 32; ++v)
    for (int u = 0; u < 64; ++u) {
      if (u % 16 == 0 || u % 16 == 15 || v % 16 == 0 || v % 16 == 15) continue;  // block edges
      for (int c = 0; c < 3; ++c)
        worst = std::max(worst, std::abs(int(back.at(u, v, c)) - int(img.at(u, v, c))));
    }
  REQUIRE(worst <= 6);
}

TEST_CASE("color reader decodes the real Replica and 7-Scenes JPEGs", "[io][color]") {
  const std::filesystem::path data(DISC_TEST_DATA_DIR);
  const auto r = disc::io::read_color_image(data / "replica_room0/results/frame000000.jpg");
  REQUIRE(r.width == 1200);
  REQUIRE(r.height == 680);
  REQUIRE(r.rgb.size() == 1200u * 680u * 3u);
  const auto s = disc::io::read_color_image(data / "7scenes_subset/frame-000000.color.jpg");
  REQUIRE(s.width == 640);
  REQUIRE(s.height == 480);
  // A real photo is not one flat colour: every channel varies.
  for (int c = 0; c < 3; ++c) {
    int lo = 255, hi = 0;
    for (std::size_t i = static_cast<std::size_t>(c); i < r.rgb.size(); i += 3) {
      lo = std::min(lo, int(r.rgb[i]));
      hi = std::max(hi, int(r.rgb[i]));
    }
    REQUIRE(hi - lo > 64);
  }
}

TEST_CASE("color reader and writers reject bad files and images naming them", "[io][color]") {
  disc_test::temp_dir dir("disc_io_color_");
  using disc_test::require_disc_error;
  const auto missing = dir.path / "missing.jpg";
  require_disc_error([&] { (void)disc::io::read_color_image(missing); },
                     "missing.jpg: no such file");
  require_disc_error([&] { (void)disc::io::read_color_image(dir.path); }, "not a regular file");
  put_bytes(dir.path / "junk.jpg", "this is not an image at all, just some text bytes");
  require_disc_error([&] { (void)disc::io::read_color_image(dir.path / "junk.jpg"); },
                     "junk.jpg: cannot decode the image");
  put_bytes(dir.path / "empty.png", "");
  require_disc_error([&] { (void)disc::io::read_color_image(dir.path / "empty.png"); },
                     "empty.png: cannot decode");
  // A PNG cut in half: the header parses, the pixel data runs out.
  disc::io::write_color_png(dir.path / "whole.png", random_image(64, 64, 5));
  const std::string whole = file_bytes(dir.path / "whole.png");
  put_bytes(dir.path / "cut.png", whole.substr(0, whole.size() / 2));
  require_disc_error([&] { (void)disc::io::read_color_image(dir.path / "cut.png"); },
                     "cut.png: cannot decode the image");
  disc::io::color_image bad{2, 2, 3, std::vector<std::uint8_t>(11)};
  require_disc_error([&] { disc::io::write_color_png(dir.path / "x.png", bad); },
                     "11 bytes for a 2 x 2 RGB image");
  bad.rgb.resize(12);
  bad.channels = 4;
  require_disc_error([&] { disc::io::write_color_png(dir.path / "x.png", bad); }, "4 channels");
  bad.channels = 3;
  require_disc_error([&] { disc::io::write_color_jpg(dir.path / "x.jpg", bad, 0); }, "quality");
  require_disc_error([&] { disc::io::write_color_png(dir.path / "no/such/dir/x.png", bad); },
                     "write failed");
}

TEST_CASE("png16 round trips exactly, also through read_depth_png", "[io][png16]") {
  disc_test::temp_dir dir("disc_io_color_");
  // 300 x 300 needs several 64 KiB stored deflate blocks; 1 x 1 and single rows are edges.
  for (auto [w, h] : std::vector<std::pair<int, int>>{{1, 1}, {5, 1}, {1, 9}, {300, 300}}) {
    const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    auto v = disc_test::random_integers<unsigned>(n, n, 0, 65535);
    std::vector<std::uint16_t> values(v.begin(), v.end());
    values[0] = 65535;
    values[n - 1] = 0;
    const auto p = dir.path / "d.png";
    disc::io::write_png16(p, w, h, values);
    const auto back = disc::io::read_png16(p);
    REQUIRE(back.width == w);
    REQUIRE(back.height == h);
    REQUIRE(back.values == values);
    // stb's depth path decodes the same file; metres = value / scale with 0 and 65535 invalid.
    const auto metres = disc::io::read_depth_png(p, 1000.0f, 65535);
    for (std::size_t i = 0; i < n; ++i) {
      const float expect =
          values[i] == 0 || values[i] == 65535 ? 0.0f : static_cast<float>(values[i]) / 1000.0f;
      REQUIRE(metres.metres[i] == expect);
    }
  }
}

TEST_CASE("png16 reader rejects 8-bit unless asked, and bad inputs", "[io][png16]") {
  disc_test::temp_dir dir("disc_io_color_");
  using disc_test::require_disc_error;
  const std::vector<std::uint8_t> grey{0, 1, 254, 255};
  const auto p8 = dir.path / "g8.png";
  REQUIRE(stbi_write_png(p8.string().c_str(), 2, 2, 1, grey.data(), 2) != 0);
  require_disc_error([&] { (void)disc::io::read_png16(p8); }, "g8.png: not a 16-bit image");
  const auto widened = disc::io::read_png16(p8, true);
  REQUIRE(widened.values == std::vector<std::uint16_t>{0, 1, 254, 255});
  disc::io::write_color_png(dir.path / "rgb.png", random_image(2, 2, 1));
  require_disc_error([&] { (void)disc::io::read_png16(dir.path / "rgb.png", true); },
                     "has 3 channels");
  require_disc_error([&] { (void)disc::io::read_png16(dir.path / "none.png"); },
                     "none.png: no such file");
  const std::vector<std::uint16_t> three(3);
  require_disc_error([&] { disc::io::write_png16(dir.path / "x.png", 2, 2, three); },
                     "3 values for a 2 x 2 image");
  require_disc_error([&] { disc::io::write_png16(dir.path / "x.png", 0, 2, {}); },
                     "size must be positive");
}

}  // namespace io_color_image_test

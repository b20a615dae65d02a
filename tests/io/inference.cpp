// disc::io::read_inference_frame / write_inference_frame: the per-frame model-output layout
// round-trips, and malformed or missing files are rejected naming the file.
#include "../support/test_support.hpp"

#include <disc/io/datasets/inference.hpp>

#include <stb/stb_image_write.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace io_inference_test {

namespace fs = std::filesystem;
using disc_test::require_disc_error;

/// A fresh temp directory, removed at scope exit.
struct temp_dir : disc_test::temp_dir {
  temp_dir() : disc_test::temp_dir("disc_io_inference_") {}
};

inline std::vector<float> random_floats(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> d(-3.0f, 3.0f);
  std::vector<float> v(n);
  for (auto& x : v)
    x = d(rng);
  return v;
}

inline disc::io::feature_grid random_grid(std::uint32_t r, std::uint32_t c, std::uint32_t ch,
                                          std::uint64_t seed) {
  return {r, c, ch, random_floats(std::size_t{r} * c * ch, seed)};
}

/// A W x H frame with `masks` masks (labels in [0, masks]), DINO 3 x 4 x 5 and CLIP 2 x 3 x 7.
inline disc::io::inference_frame random_frame(int w, int h, std::uint32_t masks,
                                              std::uint64_t seed) {
  disc::io::inference_frame f;
  f.width = w;
  f.height = h;
  const auto l = disc_test::random_integers<std::int32_t>(static_cast<std::size_t>(w * h), seed, 0,
                                                          static_cast<std::int32_t>(masks));
  f.labels = l;
  f.confidences = random_floats(masks, seed + 1);
  for (auto& c : f.confidences)
    c = std::abs(c) / 3.0f;
  f.dino = random_grid(3, 4, 5, seed + 2);
  f.clip = random_grid(2, 3, 7, seed + 3);
  f.clip_global = random_floats(7, seed + 4);
  return f;
}

inline void require_same(const disc::io::feature_grid& a, const disc::io::feature_grid& b) {
  REQUIRE(a.rows == b.rows);
  REQUIRE(a.cols == b.cols);
  REQUIRE(a.channels == b.channels);
  REQUIRE(a.values == b.values);
}

inline std::vector<float> through_half(const std::vector<float>& v) {
  std::vector<float> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i)
    out[i] = disc::to_float(disc::from_float<disc::half>(v[i]));
  return out;
}

TEST_CASE("inference frames round-trip exactly in float32", "[io][inference]") {
  temp_dir dir;
  REQUIRE(disc::io::inference_frame_dir(dir.path, 42) == dir.path / "frame_000042");
  REQUIRE(disc::io::inference_frame_dir(dir.path, 1234567) == dir.path / "frame_1234567");
  for (auto [w, h, masks] : std::vector<std::tuple<int, int, std::uint32_t>>{
           {5, 4, 0}, {5, 4, 1}, {17, 9, 300}, {1, 1, 3}}) {
    const auto f = random_frame(w, h, masks, static_cast<std::uint64_t>(w * h + masks));
    const std::int64_t id = w * 100 + masks;
    if (w == 1) {  // a 1 x 1 image holds only 1 x 1 grids
      auto g = f;
      g.dino = random_grid(1, 1, 5, 1);
      g.clip = random_grid(1, 1, 7, 2);
      disc::io::write_inference_frame(dir.path, id, g);
      const auto back = disc::io::read_inference_frame(dir.path, id);
      require_same(back.dino, g.dino);
      continue;
    }
    disc::io::write_inference_frame(dir.path, id, f);
    const auto back = disc::io::read_inference_frame(dir.path, id);
    REQUIRE(back.width == w);
    REQUIRE(back.height == h);
    REQUIRE(back.labels == f.labels);
    REQUIRE(back.confidences == f.confidences);
    REQUIRE(back.mask_count() == masks);
    require_same(back.dino, f.dino);
    require_same(back.clip, f.clip);
    REQUIRE(back.clip_global == f.clip_global);
    const auto grid = back.clip_grid();
    REQUIRE(grid.rows == 2);
    REQUIRE(grid.cols == 3);
    REQUIRE(grid.channels == 7);
    REQUIRE(grid.image_rows == static_cast<std::uint32_t>(h));
    REQUIRE(grid.image_cols == static_cast<std::uint32_t>(w));
    REQUIRE(grid.features.size() == 42);
    REQUIRE(grid.global_embedding.size() == 7);
    REQUIRE(back.dino_grid().global_embedding.size() == 0);
  }
}

TEST_CASE("inference features written as float16 read back widened", "[io][inference]") {
  temp_dir dir;
  const auto f = random_frame(8, 6, 4, 9);
  disc::io::write_inference_frame(dir.path, 0, f, true);
  const auto a = disc::io::read_npy(disc::io::inference_frame_dir(dir.path, 0) / "dino.npy");
  REQUIRE(a.dtype == disc::io::npy_dtype::float16);
  const auto back = disc::io::read_inference_frame(dir.path, 0);
  REQUIRE(back.dino.values == through_half(f.dino.values));
  REQUIRE(back.clip.values == through_half(f.clip.values));
  REQUIRE(back.clip_global == through_half(f.clip_global));
  REQUIRE(back.confidences == f.confidences);  // confidences stay float32
}

TEST_CASE("inference parts skip the feature files not asked for", "[io][inference]") {
  temp_dir dir;
  auto f = random_frame(8, 6, 4, 11);
  f.dino = {};
  disc::io::write_inference_frame(dir.path, 7, f);
  const fs::path d = disc::io::inference_frame_dir(dir.path, 7);
  REQUIRE(!fs::exists(d / "dino.npy"));
  require_disc_error([&] { (void)disc::io::read_inference_frame(dir.path, 7); },
                     "dino.npy: no such file");
  const auto back = disc::io::read_inference_frame(dir.path, 7, {.dino = false, .clip = true});
  REQUIRE(back.dino.empty());
  require_same(back.clip, f.clip);
  const auto masks_only =
      disc::io::read_inference_frame(dir.path, 7, {.dino = false, .clip = false});
  REQUIRE(masks_only.clip.empty());
  REQUIRE(masks_only.labels == f.labels);
}

TEST_CASE("inference accepts an 8-bit mask image", "[io][inference]") {
  temp_dir dir;
  const fs::path d = disc::io::inference_frame_dir(dir.path, 3);
  fs::create_directories(d);
  const std::vector<std::uint8_t> labels{0, 1, 2, 2, 1, 0};
  REQUIRE(stbi_write_png((d / "masks.png").string().c_str(), 3, 2, 1, labels.data(), 3) != 0);
  const std::vector<float> conf{0.5f, 0.25f};
  disc::io::write_npy<float>(d / "confidences.npy", std::span<const float>(conf), {2});
  const auto f = disc::io::read_inference_frame(dir.path, 3, {.dino = false, .clip = false});
  REQUIRE(f.labels == std::vector<std::int32_t>{0, 1, 2, 2, 1, 0});
  REQUIRE(f.confidences == conf);
}

TEST_CASE("inference rejects malformed files naming them", "[io][inference]") {
  temp_dir dir;
  const auto f = random_frame(8, 6, 4, 13);
  const fs::path d = disc::io::inference_frame_dir(dir.path, 1);
  const auto read = [&] {
    (void)disc::io::read_inference_frame(dir.path, 1);
  };
  require_disc_error(read, "frame_000001/masks.png: no such file");
  disc::io::write_inference_frame(dir.path, 1, f);
  read();
  // A label above the mask count, naming the pixel.
  std::vector<std::uint16_t> png(f.labels.begin(), f.labels.end());
  png[2 * 8 + 5] = 5;
  disc::io::write_png16(d / "masks.png", 8, 6, png);
  require_disc_error(read, "masks.png: label 5 at pixel (5, 2) but confidences.npy holds 4 masks");
  disc::io::write_inference_frame(dir.path, 1, f);
  const std::vector<float> two_d(8);
  disc::io::write_npy<float>(d / "confidences.npy", std::span<const float>(two_d), {2, 4});
  require_disc_error(read, "confidences.npy: has shape (2, 4); expected [N]");
  const std::vector<std::int32_t> ints(4);
  disc::io::write_npy<std::int32_t>(d / "confidences.npy", std::span<const std::int32_t>(ints),
                                    {4});
  require_disc_error(read, "confidences.npy: holds int32 but float32 was requested");
  disc::io::write_inference_frame(dir.path, 1, f);
  disc::io::write_npy<float>(d / "dino.npy", std::span<const float>(f.dino.values), {12, 5});
  require_disc_error(read, "dino.npy: has shape (12, 5); a patch grid is [h, w, C]");
  disc::io::write_npy<float>(d / "dino.npy", std::span<const float>(), {3, 0, 5});
  require_disc_error(read, "every dimension must be positive");
  const std::vector<float> fine(7 * 9 * 1);
  disc::io::write_npy<float>(d / "dino.npy", std::span<const float>(fine), {7, 9, 1});
  require_disc_error(read, "dino.npy: grid (7, 9, 1) is finer than the 6 x 8 mask image");
  disc::io::write_inference_frame(dir.path, 1, f);
  auto nan_clip = f.clip.values;
  nan_clip[4] = std::numeric_limits<float>::quiet_NaN();
  disc::io::write_npy<float>(d / "clip.npy", std::span<const float>(nan_clip), {2, 3, 7});
  require_disc_error(read, "clip.npy: value 4 is not finite");
  disc::io::write_inference_frame(dir.path, 1, f);
  const std::vector<float> g6(6);
  disc::io::write_npy<float>(d / "clip_global.npy", std::span<const float>(g6), {6});
  require_disc_error(read, "clip_global.npy: holds 6 values but clip.npy has 7 channels");
  std::ofstream(d / "clip_global.npy", std::ios::binary) << "junk";
  require_disc_error(read, "clip_global.npy: bad magic");
}

TEST_CASE("inference writer rejects what the reader would", "[io][inference]") {
  temp_dir dir;
  auto f = random_frame(4, 3, 2, 17);
  f.labels[5] = 3;
  require_disc_error([&] { disc::io::write_inference_frame(dir.path, 0, f); },
                     "label 3 at index 5 is outside [0, 2]");
  f.labels[5] = -1;
  require_disc_error([&] { disc::io::write_inference_frame(dir.path, 0, f); }, "label -1");
  f.labels[5] = 0;
  f.labels.pop_back();
  require_disc_error([&] { disc::io::write_inference_frame(dir.path, 0, f); },
                     "width * height values");
  f.labels.push_back(0);
  f.confidences[1] = std::numeric_limits<float>::infinity();
  require_disc_error([&] { disc::io::write_inference_frame(dir.path, 0, f); },
                     "confidences holds a non-finite value");
  f.confidences[1] = 0.5f;
  f.dino.values.pop_back();
  require_disc_error([&] { disc::io::write_inference_frame(dir.path, 0, f); },
                     "dino.npy holds 59 values, not rows * cols * channels");
  require_disc_error([&] { (void)disc::io::inference_frame_dir(dir.path, -1); },
                     "frame index must be in");
}

}  // namespace io_inference_test

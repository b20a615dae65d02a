// examples/python/export_inference.py --fake writes the inference layout with the standard
// library only; the library's reader must get back exactly the values its seeded stream
// defines (recomputed here), and disc_replay must map a sequence from them. Hidden tag: ctest
// runs it as tools_inference_fake only where python3 exists.
#include "tools_support.hpp"

#include <disc/io/datasets/inference.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace tools_fake_test {

using namespace tools_test;

constexpr int width = 1200, height = 680, blocks_x = 6, blocks_y = 4;
constexpr std::uint64_t seed = 7;

/// The script's splitmix64 stream and its float32-exact values in [-1, 1).
struct splitmix64 {
  std::uint64_t state;
  std::uint64_t next() {
    state += 0x9E3779B97F4A7C15ull;
    std::uint64_t z = state;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  float unit() {
    const auto k = static_cast<std::int64_t>(next() >> 40) - (std::int64_t{1} << 23);
    return static_cast<float>(static_cast<double>(k) / double(1 << 23));
  }
};

/// The script's rectangles: block b is mask (count so far + 1), every fourth one none.
inline std::vector<std::int32_t> expected_labels(std::uint32_t& masks) {
  std::vector<std::int32_t> id(blocks_x * blocks_y);
  masks = 0;
  for (std::size_t b = 0; b < id.size(); ++b)
    id[b] = b % 4 == 3 ? 0 : static_cast<std::int32_t>(++masks);
  std::vector<std::int32_t> out;
  for (int v = 0; v < height; ++v) {
    int r = 0;
    while (r + 1 < blocks_y && height * (r + 1) / blocks_y <= v)
      ++r;
    for (int u = 0; u < width; ++u)
      out.push_back(id[static_cast<std::size_t>(r * blocks_x + u * blocks_x / width)]);
  }
  return out;
}

inline void check_frame(const std::string& dir, std::int64_t frame_id) {
  const disc::io::inference_frame f = disc::io::read_inference_frame(dir, frame_id);
  REQUIRE(f.width == width);
  REQUIRE(f.height == height);
  std::uint32_t masks = 0;
  REQUIRE(f.labels == expected_labels(masks));
  REQUIRE(f.mask_count() == masks);
  splitmix64 rng{seed * 1000003 + static_cast<std::uint64_t>(frame_id)};
  for (float c : f.confidences)
    REQUIRE(c == static_cast<float>(0.75 + double(rng.unit()) / 4));
  const auto grid = [&](const disc::io::feature_grid& g, std::uint32_t rows, std::uint32_t cols,
                        std::uint32_t channels) {
    REQUIRE(g.rows == rows);
    REQUIRE(g.cols == cols);
    REQUIRE(g.channels == channels);
    for (float x : g.values)
      REQUIRE(x == rng.unit());
  };
  grid(f.dino, 4, 6, 8);
  grid(f.clip, 3, 5, 6);
  REQUIRE(f.clip_global.size() == 6);
  for (float x : f.clip_global)
    REQUIRE(x == rng.unit());
}

}  // namespace tools_fake_test

TEST_CASE("export_inference.py --fake round-trips through the inference reader", "[.][fake]") {
  using namespace tools_fake_test;
  const temp_dir dir;
  const std::string out = dir / "inference";
  const auto w = run_tool(DISC_PYTHON3,
                          {DISC_EXPORT_SCRIPT, "--fake", "--out", out, "--frames", "0,1", "--width",
                           std::to_string(width), "--height", std::to_string(height), "--seed",
                           std::to_string(seed), "--dino-grid", "4x6x8", "--clip-grid", "3x5x6"},
                          dir);
  REQUIRE(w.status == 0);
  check_frame(out, 0);
  check_frame(out, 1);
  // disc_replay maps Replica room0's first two frames from them.
  const auto r =
      run_tool(DISC_REPLAY_EXE,
               {std::string(DISC_TEST_DATA_DIR) + "/replica_room0", "--format", "replica",
                "--max-frames", "2", "--backend", "host", "--inference", out, "--no-finalize"},
               dir);
  REQUIRE(r.status == 0);
  REQUIRE(r.out.find("frame 2/2 id=1: masks=18 ") != std::string::npos);
  REQUIRE(r.out.find("summary: frames=2 ") != std::string::npos);
}

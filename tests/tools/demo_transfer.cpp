// disc_demo's surface protocol (examples/demo/transfer.hpp): the map resampled onto the truth's
// voxels equals a brute-force nearest-voxel transfer on seeded random and adversarial inputs.
#include "demo/transfer.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace tools_transfer_test {

using disc_demo::predicted_instances;
using disc_demo::voxel_coder;

/// A 12 x 10 x 8 grid of 1 m voxels from (-3, -2, -1), three ground-truth instances. Unit
/// voxels keep every squared distance an exact integer, so equidistant voxels tie exactly.
inline voxel_coder small_coder() {
  voxel_coder c;
  c.voxel_size = 1.0f;
  c.x0 = -3, c.y0 = -2, c.z0 = -1;
  c.nx = 12, c.ny = 10, c.nz = 8;
  c.radix = 4;
  return c;
}

inline disc::voxel_key key_of(const voxel_coder& c, std::uint64_t v) {
  const auto k = c.coordinates(v);
  return disc::voxel_key::pack(k.x, k.y, k.z);
}

/// Per entry of pred, the truth voxels (ascending) whose nearest predicted voxel within `radius`
/// (ties: the smallest dense index) belongs to the entry: every pair compared.
inline std::vector<std::vector<disc::voxel_key>> brute_force(
    const predicted_instances& pred, const voxel_coder& c, const std::vector<std::uint64_t>& codes,
    double radius) {
  std::vector<std::vector<disc::voxel_key>> out(pred.ids.size());
  std::uint64_t last = voxel_coder::invalid;
  for (std::uint64_t code : codes) {
    const std::uint64_t t = code / c.radix;
    if (t == last) continue;
    last = t;
    const auto tc = c.centre(t);
    double best = std::numeric_limits<double>::infinity();
    std::uint64_t best_v = voxel_coder::invalid;
    for (const auto& voxels : pred.voxels)
      for (disc::voxel_key k : voxels) {
        const std::uint64_t v = c.index(k);
        const auto pc = c.centre(v);
        const double d = std::sqrt(double(disc::squared_norm(pc - tc)));
        if (d < best || (d == best && v < best_v)) best = d, best_v = v;
      }
    if (best_v == voxel_coder::invalid || best > radius) continue;
    for (std::size_t p = 0; p < pred.voxels.size(); ++p)
      for (disc::voxel_key k : pred.voxels[p])
        if (c.index(k) == best_v) out[p].push_back(key_of(c, t));
  }
  return out;
}

inline void check_equal(const predicted_instances& got,
                        const std::vector<std::vector<disc::voxel_key>>& want) {
  REQUIRE(got.voxels.size() == want.size());
  for (std::size_t p = 0; p < want.size(); ++p) {
    INFO("entry " << p);
    REQUIRE(got.voxels[p].size() == want[p].size());
    for (std::size_t i = 0; i < want[p].size(); ++i)
      REQUIRE(got.voxels[p][i].bits == want[p][i].bits);
  }
}

}  // namespace tools_transfer_test

TEST_CASE("transfer_to_truth equals a brute-force nearest-voxel transfer", "[transfer]") {
  using namespace tools_transfer_test;
  const voxel_coder c = small_coder();
  const std::uint64_t cells = c.nx * c.ny * c.nz;
  std::mt19937_64 rng(18);
  for (int trial = 0; trial < 40; ++trial) {
    std::uniform_int_distribution<std::uint64_t> cell(0, cells - 1);
    predicted_instances pred;
    const int instances = trial % 5;  // 0: an empty map
    for (int p = 0; p < instances; ++p) {
      std::vector<std::uint64_t> v(1 + rng() % 60);
      for (auto& x : v)
        x = cell(rng);
      if (p == 1 && !pred.voxels.empty())  // overlapping instances: voxels held twice
        for (std::size_t i = 0; i < pred.voxels[0].size() && i < 10; ++i)
          v.push_back(c.index(pred.voxels[0][i]));
      std::sort(v.begin(), v.end());
      v.erase(std::unique(v.begin(), v.end()), v.end());
      pred.ids.push_back(static_cast<std::uint32_t>(3 * p + 1));
      pred.voxels.emplace_back();
      for (std::uint64_t x : v)
        pred.voxels.back().push_back(key_of(c, x));
    }
    std::vector<std::uint64_t> codes(trial == 7 ? 0 : 1 + rng() % 200);  // trial 7: no truth
    for (auto& code : codes)  // a voxel may hold several instances
      code = c.code(cell(rng), static_cast<std::uint32_t>(1 + rng() % 3));
    std::sort(codes.begin(), codes.end());
    codes.erase(std::unique(codes.begin(), codes.end()), codes.end());
    for (double radius : {0.0, 1.5, 5.0, double(INFINITY)}) {
      INFO("trial " << trial << " radius " << radius);
      check_equal(disc_demo::transfer_to_truth(disc::host{}, pred, c, codes, radius),
                  brute_force(pred, c, codes, radius));
    }
  }
}

TEST_CASE("transfer_to_truth: a truth voxel the map holds takes every instance holding it",
          "[transfer]") {
  using namespace tools_transfer_test;
  const voxel_coder c = small_coder();
  const std::uint64_t a = c.index(0, 0, 0), b = c.index(1, 0, 0), far = c.index(8, 7, 6);
  predicted_instances pred;
  pred.ids = {5, 9, 12};
  pred.voxels = {{key_of(c, a)}, {key_of(c, a), key_of(c, b)}, {key_of(c, far)}};
  std::vector<std::uint64_t> codes = {c.code(a, 1), c.code(a, 2), c.code(b, 2)};
  std::sort(codes.begin(), codes.end());
  const auto got = disc_demo::transfer_to_truth(disc::host{}, pred, c, codes, 0.0);
  REQUIRE(got.ids == pred.ids);
  REQUIRE(got.voxels[0].size() == 1);  // voxel a once, though two truth instances hold it
  CHECK(got.voxels[0][0].bits == key_of(c, a).bits);
  REQUIRE(got.voxels[1].size() == 2);
  CHECK(got.voxels[2].empty());  // nothing of the truth near it
}

// voxel_key packing, neighbours, point-to-voxel and the hash's behaviour on structured keys.
#include "../support/test_support.hpp"

#include <disc/hash.hpp>
#include <disc/voxel.hpp>

#include <set>
#include <unordered_map>

namespace voxel_key_test {

/// Distinct home slots of `keys` in a table of `slots` (a power of two) under murmur_hash.
std::size_t distinct_homes(const std::vector<disc::voxel_key>& keys, std::size_t slots,
                           std::size_t& worst) {
  std::unordered_map<std::size_t, std::size_t> load;
  for (auto k : keys)
    ++load[disc::murmur_hash{}(k) & (slots - 1)];
  worst = 0;
  for (auto& [slot, n] : load)
    worst = std::max(worst, n);
  return load.size();
}

}  // namespace voxel_key_test

TEST_CASE("voxel keys round-trip every coordinate, including the extremes", "[voxel]") {
  const std::int32_t lo = disc::voxel_key::min_coordinate, hi = disc::voxel_key::max_coordinate;
  std::vector<std::array<std::int64_t, 3>> cases = {{0, 0, 0},   {lo, lo, lo}, {hi, hi, hi},
                                                    {lo, hi, 0}, {-1, -1, -1}, {1, -2, 3}};
  auto r = disc_test::random_integers<std::int64_t>(3000, 5, lo, hi);
  for (std::size_t i = 0; i < r.size(); i += 3)
    cases.push_back({r[i], r[i + 1], r[i + 2]});
  for (auto [x, y, z] : cases) {
    auto k = disc::voxel_key::from_coordinates(x, y, z);
    REQUIRE(k.x() == x);
    REQUIRE(k.y() == y);
    REQUIRE(k.z() == z);
    REQUIRE((k.bits >> 63) == 0);  // the sentinel bit stays clear
  }
  disc_test::require_disc_error([&] { disc::voxel_key::from_coordinates(hi + 1, 0, 0); },
                                "disc::voxel_key: coordinates (1048576, 0, 0) outside");
  disc_test::require_disc_error([&] { disc::voxel_key::from_coordinates(0, 0, lo - 1); },
                                "outside [-2^20, 2^20 - 1]");
}

TEST_CASE("voxel keys order lexicographically by (x, y, z)", "[voxel]") {
  auto r = disc_test::random_integers<std::int32_t>(3000, 6, -50, 50);
  std::vector<std::array<std::int32_t, 3>> coords;
  for (std::size_t i = 0; i < r.size(); i += 3)
    coords.push_back({r[i], r[i + 1], r[i + 2]});
  for (std::size_t i = 1; i < coords.size(); ++i) {
    auto a = disc::voxel_key::pack(coords[i - 1][0], coords[i - 1][1], coords[i - 1][2]);
    auto b = disc::voxel_key::pack(coords[i][0], coords[i][1], coords[i][2]);
    REQUIRE((a < b) == (coords[i - 1] < coords[i]));
    REQUIRE((a == b) == (coords[i - 1] == coords[i]));
  }
}

TEST_CASE("neighbour offsets list faces, then edges, then corners", "[voxel]") {
  std::set<std::array<int, 3>> seen;
  for (int i = 0; i < 26; ++i) {
    auto o = disc::neighbour_offset(i);
    int nonzero = (o.x != 0) + (o.y != 0) + (o.z != 0);
    REQUIRE(nonzero == (i < 6 ? 1 : i < 18 ? 2 : 3));
    REQUIRE(seen.insert({o.x, o.y, o.z}).second);
  }
  REQUIRE(seen.size() == 26);
  auto k = disc::voxel_key::pack(5, -7, 9);
  disc::voxel_key n;
  REQUIRE(k.offset(-1, 1, 0, n));
  REQUIRE(n == disc::voxel_key::pack(4, -6, 9));
  auto edge = disc::voxel_key::pack(disc::voxel_key::max_coordinate, 0, 0);
  n = k;
  REQUIRE_FALSE(edge.offset(1, 0, 0, n));
  REQUIRE(n == k);  // untouched
}

TEST_CASE("voxel_of floors, anchors at the origin and rejects bad points", "[voxel]") {
  disc::voxel_key k;
  const float s = 0.025f;
  REQUIRE(disc::voxel_of({0.0f, 0.0f, 0.0f}, s, k) == disc::voxel_status::ok);
  REQUIRE(k == disc::voxel_key::pack(0, 0, 0));
  REQUIRE(disc::voxel_of({-0.001f, 0.0249f, 0.05f}, s, k) == disc::voxel_status::ok);
  REQUIRE(k == disc::voxel_key::pack(-1, 0, static_cast<std::int32_t>(std::floor(0.05f / s))));
  REQUIRE(disc::voxel_of({1.0f, -1.0f, 2.5f}, 0.5f, k) == disc::voxel_status::ok);
  REQUIRE(k == disc::voxel_key::pack(2, -2, 5));  // exact multiples fall into the upper voxel
  auto c = k.centre(0.5f);
  REQUIRE(c.x == 1.25f);
  REQUIRE(c.y == -0.75f);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  REQUIRE(disc::voxel_of({nan, 0, 0}, s, k) == disc::voxel_status::non_finite);
  REQUIRE(disc::voxel_of({0, -inf, 0}, s, k) == disc::voxel_status::non_finite);
  REQUIRE(disc::voxel_of({1e30f, 0, 0}, s, k) == disc::voxel_status::out_of_range);
  REQUIRE(disc::voxel_of({(1 << 20) * 1.0f, 0, 0}, 1.0f, k) == disc::voxel_status::out_of_range);
  REQUIRE(disc::voxel_of({-(1 << 20) * 1.0f, 0, 0}, 1.0f, k) == disc::voxel_status::ok);
}

TEST_CASE("murmur_hash spreads planes, lines and dense cubes like random keys", "[voxel][hash]") {
  std::vector<std::vector<disc::voxel_key>> shapes(4);
  for (int x = 0; x < 64; ++x)
    for (int y = 0; y < 64; ++y)
      for (int z = 0; z < 64; ++z)
        shapes[0].push_back(disc::voxel_key::pack(x - 32, y, z));
  for (int x = 0; x < 512; ++x)
    for (int y = 0; y < 512; ++y)
      shapes[1].push_back(disc::voxel_key::pack(x, y, 7));  // z plane
  for (int x = 0; x < 512; ++x)
    for (int z = 0; z < 512; ++z)
      shapes[2].push_back(disc::voxel_key::pack(x, -3, z));  // y plane
  for (int i = 0; i < 262144; ++i)
    shapes[3].push_back(disc::voxel_key::pack(0, 0, i - 131072));
  for (auto& keys : shapes) {
    std::size_t slots = std::bit_ceil(keys.size() * 2), worst = 0;
    // A uniform hash fills m (1 - e^{-n/m}) = 0.393 m distinct homes for n = m / 2 keys.
    double expected = slots * (1 - std::exp(-0.5));
    double homes = static_cast<double>(voxel_key_test::distinct_homes(keys, slots, worst));
    CAPTURE(keys.size(), homes, expected, worst);
    REQUIRE(homes > 0.98 * expected);
    REQUIRE(worst <= 12);
  }
}

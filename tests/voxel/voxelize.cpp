// disc::voxelize against a brute-force std::map of floor(p / s), for both methods and backends.
#include "../support/test_support.hpp"

#include <disc/io/depth_image.hpp>
#include <disc/io/trajectory.hpp>
#include <disc/voxel.hpp>

#include <cmath>
#include <map>
#include <string>

namespace voxelize_test {

struct reference_voxel {
  std::uint32_t count = 0;
  double x = 0, y = 0, z = 0;
};
using reference = std::map<std::array<std::int64_t, 3>, reference_voxel>;

std::array<std::int64_t, 3> cell(disc::vec3f p, float s) {
  return {static_cast<std::int64_t>(std::floor(p.x / s)),
          static_cast<std::int64_t>(std::floor(p.y / s)),
          static_cast<std::int64_t>(std::floor(p.z / s))};
}

reference brute_force(const std::vector<disc::vec3f>& points, float s) {
  reference out;
  for (auto p : points) {
    if (!disc::is_finite(p)) continue;
    auto& v = out[cell(p, s)];
    ++v.count;
    v.x += p.x;
    v.y += p.y;
    v.z += p.z;
  }
  return out;
}

std::vector<disc::vec3f> random_cloud(std::size_t n, std::uint64_t seed, float extent) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> d(0.0f, extent);
  std::vector<disc::vec3f> out(n);
  for (auto& p : out)
    p = {d(rng), d(rng), d(rng) + 1.0f};
  return out;
}

template <class P>
void check(const P& policy, const std::vector<disc::vec3f>& points, float s,
           disc::voxelize_method method) {
  auto want = brute_force(points, s);
  auto grid = disc::voxelize(policy, disc_test::on(policy, points), s, {true, method});
  REQUIRE(grid.size() == want.size());
  auto keys = disc::to_host(policy, grid.keys);
  auto counts = disc::to_host(policy, grid.counts);
  auto centroids = disc::to_host(policy, grid.centroids);
  std::size_t j = 0, bad = 0;
  for (auto& [c, v] : want) {  // std::map order = lexicographic (x, y, z) = key order
    bad +=
        keys[j]
        != disc::voxel_key::pack(static_cast<std::int32_t>(c[0]), static_cast<std::int32_t>(c[1]),
                                 static_cast<std::int32_t>(c[2]));
    bad += counts[j] != v.count;
    bad += std::abs(centroids[j].x - v.x / v.count) > 1e-3 * s;
    bad += std::abs(centroids[j].y - v.y / v.count) > 1e-3 * s;
    bad += std::abs(centroids[j].z - v.z / v.count) > 1e-3 * s;
    ++j;
  }
  REQUIRE(bad == 0);
  auto pv = disc::to_host(policy, grid.point_voxel);
  std::size_t skipped = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!disc::is_finite(points[i])) {
      ++skipped;
      bad += pv[i] != grid.no_voxel;
      continue;
    }
    auto c = cell(points[i], s);
    bad += pv[i] >= keys.size() || keys[pv[i]].x() != c[0] || keys[pv[i]].y() != c[1]
           || keys[pv[i]].z() != c[2];
  }
  REQUIRE(bad == 0);
  REQUIRE(grid.skipped_non_finite == skipped);
}

}  // namespace voxelize_test

using namespace voxelize_test;

TEMPLATE_TEST_CASE("voxelize matches brute force on random, duplicate and boundary points",
                   "[voxel]", DISC_TEST_POLICIES) {
  auto policy = disc_test::make_policy<TestType>();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (auto method : {disc::voxelize_method::sort, disc::voxelize_method::hash}) {
    CAPTURE(static_cast<int>(method));
    check(policy, {}, 0.1f, method);
    check(policy, {{0.5f, 0.5f, 0.5f}}, 0.1f, method);
    check(policy, random_cloud(200'000, 1, 1.0f), 0.025f, method);
    check(policy, random_cloud(50'000, 2, 1000.0f), 7.0f, method);  // far from the origin
    // Bounds of more than 2^32 cells: the sort path falls back from 32-bit frame codes to keys.
    std::vector<disc::vec3f> wide;
    auto coords = disc_test::random_integers<std::int32_t>(60'000, 4, -1'000'000, 1'000'000);
    for (std::size_t i = 0; i + 2 < coords.size(); i += 3)
      wide.push_back({coords[i] + 0.5f, coords[i + 1] * 1.0f, coords[i + 2] - 0.25f});
    wide.push_back({-1.0e6f, -1.0e6f, -1.0e6f});
    wide.push_back({1.0e6f, 1.0e6f, 1.0e6f});
    check(policy, wide, 1.0f, method);
    std::vector<disc::vec3f> dup(10'000, disc::vec3f{-3.0f, 2.0f, 1.0f});
    check(policy, dup, 0.05f, method);
    std::vector<disc::vec3f> grid_points;  // exactly on voxel faces, both signs
    for (int i = -20; i <= 20; ++i)
      for (int j = -20; j <= 20; ++j)
        grid_points.push_back({i * 0.5f, j * 0.5f, (i + j) * 0.25f});
    check(policy, grid_points, 0.5f, method);
    auto with_nan = random_cloud(10'000, 3, 0.3f);
    for (std::size_t i = 0; i < with_nan.size(); i += 7)
      with_nan[i].y = nan;
    with_nan[1].z = std::numeric_limits<float>::infinity();
    check(policy, with_nan, 0.02f, method);
    std::vector<disc::vec3f> all_nan(100, disc::vec3f{nan, nan, nan});
    check(policy, all_nan, 0.02f, method);
  }
}

TEMPLATE_TEST_CASE("voxelize rejects bad sizes and out-of-range points", "[voxel]",
                   DISC_TEST_POLICIES) {
  auto policy = disc_test::make_policy<TestType>();
  std::vector<disc::vec3f> points = {{0, 0, 0}, {1, 1, 1}, {0, 3e6f, 0}};
  disc_test::require_disc_error(
      [&] { disc::voxelize(policy, disc_test::on(policy, points), 0.0f); },
      "disc::voxelize: voxel size must be positive and finite");
  disc_test::require_disc_error(
      [&] {
        disc::voxelize(policy, disc_test::on(policy, points),
                       std::numeric_limits<float>::quiet_NaN());
      },
      "voxel size must be positive");
  disc_test::require_disc_error(
      [&] { disc::voxelize(policy, disc_test::on(policy, points), 1.0f); },
      "disc::voxelize: point 2 lies outside the voxel key range");
}

#if DISC_HAS_CUDA
TEST_CASE("host and cuda voxelize give the same voxels", "[voxel][cuda]") {
  auto points = random_cloud(500'000, 9, 2.0f);
  auto host = disc::voxelize(disc::host{}, points, 0.025f, {true});
  auto dev = disc::voxelize(disc::cuda{}, disc::to_buffer(disc::cuda{}, points), 0.025f, {true});
  REQUIRE(disc::to_host(disc::host{}, host.keys) == disc::to_host(disc::cuda{}, dev.keys));
  REQUIRE(disc::to_host(disc::host{}, host.counts) == disc::to_host(disc::cuda{}, dev.counts));
  REQUIRE(disc::to_host(disc::host{}, host.point_voxel)
          == disc::to_host(disc::cuda{}, dev.point_voxel));
}
#endif

TEMPLATE_TEST_CASE("voxelize matches brute force on real Replica and 7-Scenes frames", "[voxel]",
                   DISC_TEST_POLICIES) {
  auto policy = disc_test::make_policy<TestType>();
  const std::string root = DISC_TEST_DATA_DIR;
  auto replica = disc::io::read_depth_png(root + "/replica_room0/results/depth000000.png", 6553.5f);
  auto replica_pose = disc::io::read_poses(root + "/replica_room0/traj.txt").at(3);
  auto points = disc::io::backproject(replica, 600.0f, 600.0f, 599.5f, 339.5f, replica_pose);
  REQUIRE(points.size() > 500'000);
  check(policy, points, 0.025f, disc::voxelize_method::sort);
  check(policy, points, 0.05f, disc::voxelize_method::hash);
  auto seven =
      disc::io::read_depth_png(root + "/7scenes_subset/frame-000000.depth.png", 1000.0f, 65535);
  auto seven_pose = disc::io::read_poses(root + "/7scenes_subset/frame-000000.pose.txt").at(0);
  auto seven_points = disc::io::backproject(seven, 585.0f, 585.0f, 320.0f, 240.0f, seven_pose);
  check(policy, seven_points, 0.025f, disc::voxelize_method::automatic);
}

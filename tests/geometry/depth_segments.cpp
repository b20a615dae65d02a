// disc::depth_segments on synthetic depth whose regions are known (a depth step, a crease, a
// small patch under min_pixels, holes) and on the real Replica frame, identical on both
// backends.
#include "../support/test_support.hpp"

#include <disc/geometry/depth_segments.hpp>
#include <disc/io/depth_image.hpp>

#include <algorithm>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace geometry_depth_segments_test {

constexpr int W = 80, H = 60;
inline disc::pinhole_camera camera() {
  return {70.0f, 70.0f, 39.5f, 29.5f, W, H};
}

/// Columns < 30: a wall at 2 m; columns 30..54: a wall at 3 m; columns >= 55: a plane folding
/// away from the 3 m wall (a crease, no depth jump); a 4 x 4 patch at 1 m (16 px); a hole row.
inline std::vector<float> depth() {
  std::vector<float> d(W * H);
  const auto cam = camera();
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      float z = u < 30 ? 2.0f : 3.0f;
      if (u >= 55) {
        // Plane through the crease line x = X(55) at z = 3 with normal (0.6, 0, -0.8).
        const disc::vec3f n{0.6f, 0.0f, -0.8f}, x0 = cam.unproject(55.0f, 0.0f, 3.0f);
        z = disc::dot(n, x0) / disc::dot(n, cam.ray(static_cast<float>(u), static_cast<float>(v)));
      }
      if (u >= 10 && u < 14 && v >= 10 && v < 14) z = 1.0f;
      d[static_cast<std::size_t>(v * W + u)] = v == 40 ? 0.0f : z;
    }
  return d;
}

}  // namespace geometry_depth_segments_test

TEMPLATE_TEST_CASE("depth_segments finds the smooth regions", "[geometry]", DISC_TEST_POLICIES) {
  using namespace geometry_depth_segments_test;
  const auto policy = disc_test::make_policy<TestType>();
  const auto d = depth();
  auto db = disc_test::on(policy, d);
  disc::depth_segment_config cfg;
  cfg.min_pixels = 20;
  const auto s = disc::depth_segments(policy, camera(), disc::depth_view::metres(db, W, H), cfg);
  const auto labels = disc::to_host(policy, s.labels);
  // Regions: {2 m wall, 3 m wall, folded plane} x {above, below the hole row}.
  REQUIRE(s.count == 6);
  std::map<std::int32_t, std::set<int>> columns_of;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const std::int32_t l = labels[static_cast<std::size_t>(v * W + u)];
      const bool patch = u >= 9 && u < 15 && v >= 9 && v < 15;  // the patch and its rim
      if (v == 40 || v == 39 || v == 41) continue;  // the hole and its one-sided neighbours
      if (patch) continue;
      REQUIRE(l > 0);
      columns_of[l].insert(u < 30 ? 0 : (u < 55 ? 1 : 2));
    }
  for (const auto& [l, regions] : columns_of)
    REQUIRE(regions.size() == 1);                               // no label spans two surfaces
  REQUIRE(labels[static_cast<std::size_t>(11 * W + 11)] == 0);  // 16 px < min_pixels
  REQUIRE(labels[static_cast<std::size_t>(40 * W + 20)] == 0);  // no depth
  // Labels are numbered by first pixel: the top-left region is 1.
  REQUIRE(labels[0] == 1);
  disc_test::require_disc_error(
      [&] {
        disc::depth_segment_config bad;
        bad.max_normal_angle = -1;
        (void)disc::depth_segments(policy, camera(), disc::depth_view::metres(db, W, H), bad);
      },
      "max_normal_angle");
}

TEMPLATE_TEST_CASE("depth_segments on the Replica frame", "[geometry]", DISC_TEST_POLICIES) {
  using namespace geometry_depth_segments_test;
  const auto policy = disc_test::make_policy<TestType>();
  const std::string root = DISC_TEST_DATA_DIR;
  const auto img =
      disc::io::read_depth_png(root + "/replica_room0/results/depth000000.png", 6553.5f);
  const disc::pinhole_camera cam{600.0f, 600.0f, 599.5f, 339.5f, img.width, img.height};
  auto db = disc_test::on(policy, img.metres);
  const auto s =
      disc::depth_segments(policy, cam, disc::depth_view::metres(db, cam.width, cam.height));
  const auto labels = disc::to_host(policy, s.labels);
  REQUIRE(s.count >= 5);
  std::vector<std::size_t> area(s.count + 1, 0);
  for (auto l : labels) {
    REQUIRE(l >= 0);
    REQUIRE(static_cast<std::uint32_t>(l) <= s.count);
    ++area[static_cast<std::size_t>(l)];
  }
  for (std::uint32_t k = 1; k <= s.count; ++k)
    REQUIRE(area[k] >= 400);
  // Most of a room's pixels lie on large smooth surfaces.
  REQUIRE(area[0] < labels.size() / 2);
}

#if DISC_HAS_CUDA
TEST_CASE("depth_segments is identical on both backends", "[geometry][cuda]") {
  using namespace geometry_depth_segments_test;
  const std::string root = DISC_TEST_DATA_DIR;
  const auto img =
      disc::io::read_depth_png(root + "/replica_room0/results/depth000000.png", 6553.5f);
  const disc::pinhole_camera cam{600.0f, 600.0f, 599.5f, 339.5f, img.width, img.height};
  auto run = [&](const auto& policy) {
    auto db = disc_test::on(policy, img.metres);
    return disc::to_host(
        policy,
        disc::depth_segments(policy, cam, disc::depth_view::metres(db, cam.width, cam.height))
            .labels);
  };
  // Normals differ in the last bits between the backends (FMA contraction on the device), so an
  // edge whose angle sits exactly at the threshold may differ: the partitions must agree on
  // nearly every pixel (each host region maps to one CUDA region).
  const auto a = run(disc::host{}), b = run(disc::cuda{});
  REQUIRE(a.size() == b.size());
  std::map<std::int32_t, std::map<std::int32_t, std::size_t>> pairs;
  for (std::size_t i = 0; i < a.size(); ++i)
    ++pairs[a[i]][b[i]];
  std::size_t agree = 0;
  for (const auto& [la, row] : pairs) {
    std::size_t best = 0;
    for (const auto& [lb, n] : row)
      best = std::max(best, n);
    agree += best;
  }
  INFO(agree << " of " << a.size() << " pixels agree");
  REQUIRE(agree * 1000 >= a.size() * 995);
}
#endif

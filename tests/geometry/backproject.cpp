// disc::backproject_segments: exact points on hand-computed pixels for float and uint16 depth,
// strides, invalid depths, range limits, poses, label images and binary stacks; input errors.
#include "../support/test_support.hpp"

#include <disc/geometry.hpp>

#include <cmath>
#include <limits>
#include <vector>

namespace geometry_backproject_test {

constexpr int W = 4, H = 3;

// fx = 2, fy = 4, cx = 1.5, cy = 1: pixel (u, v) at depth z is ((u - 1.5) z / 2, (v - 1) z / 4, z).
inline disc::pinhole_camera camera() {
  return {2.0f, 4.0f, 1.5f, 1.0f, W, H};
}

// Rotation by 90 degrees about z, then translation (10, 20, 30): (x, y, z) -> (-y + 10, x + 20, z +
// 30).
inline Eigen::Matrix4f pose() {
  Eigen::Matrix4f m;
  m << 0, -1, 0, 10, 1, 0, 0, 20, 0, 0, 1, 30, 0, 0, 0, 1;
  return m;
}

// Labels:        Depth (metres):
//  1 1 2 0        2  4  NaN 1
//  1 0 2 2        0  1  8   2
//  3 3 2 1        2  2  4   100
inline std::vector<std::int32_t> labels() {
  return {1, 1, 2, 0, 1, 0, 2, 2, 3, 3, 2, 1};
}
inline std::vector<float> depth_metres() {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  return {2, 4, nan, 1, 0, 1, 8, 2, 2, 2, 4, 100};
}

struct result {
  std::vector<std::uint32_t> offsets, pixel;
  std::vector<disc::vec3f> points;
  std::size_t skipped = 0;
};

template <class P>
result run(const P& policy, const disc::depth_view& depth, const disc::frame_masks& masks,
           const Eigen::Matrix4f& pose_matrix, int stride = 1) {
  disc::mask_filter_config c;
  c.min_area = 0;
  c.min_depth_points = 0;
  auto f = disc::filter_masks(policy, camera(), depth, masks, c);
  auto s = disc::backproject_segments(policy, camera(), depth, pose_matrix, masks, f, {stride});
  return {disc::to_host(policy, s.offsets), disc::to_host(policy, s.pixel),
          disc::to_host(policy, s.points), s.skipped_invalid_depth};
}

inline disc::vec3f world(int u, int v, float z) {
  const float x = (static_cast<float>(u) - 1.5f) * z / 2.0f,
              y = (static_cast<float>(v) - 1.0f) * z / 4.0f;
  return {-y + 10.0f, x + 20.0f, z + 30.0f};
}

inline void check_points(const result& r, const std::vector<float>& d) {
  REQUIRE(r.points.size() == r.pixel.size());
  for (std::size_t i = 0; i < r.points.size(); ++i) {
    const int p = static_cast<int>(r.pixel[i]);
    const auto want = world(p % W, p / W, d[static_cast<std::size_t>(p)]);
    CHECK(r.points[i].x == Approx(want.x).epsilon(1e-6));
    CHECK(r.points[i].y == Approx(want.y).epsilon(1e-6));
    CHECK(r.points[i].z == Approx(want.z).epsilon(1e-6));
  }
}

}  // namespace geometry_backproject_test

TEMPLATE_TEST_CASE("backproject_segments on hand-computed pixels", "[geometry]",
                   DISC_TEST_POLICIES) {
  using namespace geometry_backproject_test;
  using V = std::vector<std::uint32_t>;
  auto policy = disc_test::make_policy<TestType>();
  const auto d = depth_metres();
  auto depth = disc_test::on(policy, d);
  auto lab = disc_test::on(policy, labels());
  auto masks = disc::frame_masks::from_labels(lab, 3, W, H);
  SECTION("float metres, pose applied, NaN and 0 skipped") {
    auto r = run(policy, disc::depth_view::metres(depth, W, H), masks, pose());
    CHECK(r.offsets == V{0, 3, 6, 8});
    CHECK(r.pixel == V{0, 1, 11, 6, 7, 10, 8, 9});
    CHECK(r.skipped == 2);  // pixel 2 (NaN) of mask 2, pixel 4 (0) of mask 1
    check_points(r, d);
    // pixel 0: camera (-1.5, -0.5, 2) -> world (10.5, 18.5, 32); pixel 11: (75, 25, 100).
    CHECK(r.points[0].x == 10.5f);
    CHECK(r.points[0].y == 18.5f);
    CHECK(r.points[0].z == 32.0f);
    CHECK(r.points[2].x == -15.0f);
    CHECK(r.points[2].y == 95.0f);
    CHECK(r.points[2].z == 130.0f);
  }
  SECTION("depth range limits are inclusive") {
    auto r = run(policy, disc::depth_view::metres(depth, W, H, 2.0f, 8.0f), masks, pose());
    // mask 1: pixels 0 (2), 1 (4), 11 (100 > 8 skipped); mask 2: 6 (8), 7 (2), 10 (4); mask 3: 8, 9
    CHECK(r.offsets == V{0, 2, 5, 7});
    CHECK(r.pixel == V{0, 1, 6, 7, 10, 8, 9});
    CHECK(r.skipped == 3);  // pixels 4 (0), 11 (100 > 8), 2 (NaN)
    check_points(r, d);
  }
  SECTION("uint16 with a scale and an invalid value") {
    std::vector<std::uint16_t> raw{2000, 4000, 65535, 1000, 0,    1000,
                                   8000, 2000, 2000,  2000, 4000, 60000};
    auto depth16 = disc_test::on(policy, raw);
    auto r = run(policy, disc::depth_view::scaled(depth16, W, H, 1000.0f, 65535), masks, pose());
    CHECK(r.offsets == V{0, 3, 6, 8});
    CHECK(r.pixel == V{0, 1, 11, 6, 7, 10, 8, 9});
    CHECK(r.skipped == 2);
    auto d16 = d;
    d16[11] = 60.0f;
    check_points(r, d16);
  }
  SECTION("stride 2 keeps even columns and rows") {
    auto r = run(policy, disc::depth_view::metres(depth, W, H), masks, pose(), 2);
    // even (u, v): pixels 0, 2, 8, 10 -> mask 1: 0; mask 2: 2 (NaN, skipped), 10; mask 3: 8
    CHECK(r.offsets == V{0, 1, 2, 3});
    CHECK(r.pixel == V{0, 10, 8});
    CHECK(r.skipped == 1);
    check_points(r, d);
  }
}

TEMPLATE_TEST_CASE("backproject_segments of a binary stack with overlaps and dropped masks",
                   "[geometry]", DISC_TEST_POLICIES) {
  using namespace geometry_backproject_test;
  using V = std::vector<std::uint32_t>;
  auto policy = disc_test::make_policy<TestType>();
  const auto d = depth_metres();
  auto depth = disc_test::on(policy, d);
  std::vector<std::uint8_t> stack(3 * W * H, 0);
  for (int p : {0, 1, 5, 6})
    stack[static_cast<std::size_t>(p)] = 1;  // mask 0
  for (int p : {3})
    stack[static_cast<std::size_t>(W * H + p)] = 1;  // mask 1: dropped (confidence)
  for (int p : {1, 3, 4, 11})
    stack[static_cast<std::size_t>(2 * W * H + p)] = 1;  // mask 2, overlaps mask 0 at 1
  auto bin = disc_test::on(policy, stack);
  auto conf = disc_test::on(policy, std::vector<float>{0.9f, 0.1f, 0.3f});
  auto masks = disc::frame_masks::from_binary(bin, 3, W, H, conf);
  auto r = run(policy, disc::depth_view::metres(depth, W, H), masks, pose());
  CHECK(r.offsets == V{0, 4, 7});
  CHECK(r.pixel == V{0, 1, 5, 6, 1, 3, 11});
  CHECK(r.skipped == 1);  // pixel 4 of mask 2
  check_points(r, d);
}

TEMPLATE_TEST_CASE("backproject_segments checks its inputs", "[geometry]", DISC_TEST_POLICIES) {
  using namespace geometry_backproject_test;
  auto policy = disc_test::make_policy<TestType>();
  auto depth = disc_test::on(policy, depth_metres());
  auto lab = disc_test::on(policy, labels());
  auto masks = disc::frame_masks::from_labels(lab, 3, W, H);
  auto dv = disc::depth_view::metres(depth, W, H);
  auto f = disc::filter_masks(policy, camera(), dv, masks);
  auto call = [&](const Eigen::Matrix4f& m, int stride = 1) {
    disc::backproject_segments(policy, camera(), dv, m, masks, f, {stride});
  };
  Eigen::Matrix4f bad = pose();
  bad(0, 3) = NAN;
  disc_test::require_disc_error([&] { call(bad); },
                                "disc::backproject_segments: pose has a NaN or infinite entry");
  bad = pose();
  bad.topLeftCorner<3, 3>() *= 1.1f;
  disc_test::require_disc_error([&] { call(bad); }, "pose is not rigid");
  bad = pose();
  bad.row(2) *= -1.0f;
  disc_test::require_disc_error([&] { call(bad); }, "det R");
  bad = pose();
  bad(3, 0) = 0.5f;
  disc_test::require_disc_error([&] { call(bad); }, "last row");
  disc_test::require_disc_error([&] { call(pose(), 0); }, "stride must be at least 1");
  auto other = disc::frame_masks::from_labels(lab, 2, W, H);
  disc_test::require_disc_error(
      [&] { disc::backproject_segments(policy, camera(), dv, pose(), other, f); },
      "the filter result has 3 masks but masks has 2");
  auto dv_bad = disc::depth_view::scaled({}, W, H, 0.0f);
  disc_test::require_disc_error(
      [&] { disc::backproject_segments(policy, camera(), dv_bad, pose(), masks, f); },
      "exactly one of");
  Eigen::Isometry3f iso = Eigen::Isometry3f::Identity();
  auto s = disc::backproject_segments(policy, camera(), dv, iso, masks, f);
  CHECK(s.segment_count == f.kept_count);
}

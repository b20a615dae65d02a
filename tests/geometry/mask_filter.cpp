// disc::compute_mask_stats and disc::filter_masks: statistics against brute force, every filter
// rule exactly at its boundary, label images and binary stacks, and input errors.
#include "../support/test_support.hpp"

#include <disc/geometry.hpp>

#include <cmath>
#include <limits>
#include <vector>

namespace geometry_mask_filter_test {

constexpr int W = 20, H = 10;

inline disc::pinhole_camera camera() {
  return {10.0f, 10.0f, 9.5f, 4.5f, W, H};
}

/// Labels with rectangle [u0, u1) x [v0, v1) set to `id`.
inline void rect(std::vector<std::int32_t>& l, int u0, int v0, int u1, int v1, int id) {
  for (int v = v0; v < v1; ++v)
    for (int u = u0; u < u1; ++u)
      l[static_cast<std::size_t>(v * W + u)] = id;
}

/// A binary mask of the rectangle.
inline std::vector<std::uint8_t> box(int u0, int v0, int u1, int v1) {
  std::vector<std::uint8_t> m(W * H, 0);
  for (int v = v0; v < v1; ++v)
    for (int u = u0; u < u1; ++u)
      m[static_cast<std::size_t>(v * W + u)] = 1;
  return m;
}

/// A config that keeps everything, to isolate one rule.
inline disc::mask_filter_config permissive() {
  disc::mask_filter_config c;
  c.min_confidence = -1.0f;
  c.min_area = 0;
  c.max_bbox_ratio = 1.0;
  c.max_aspect_ratio = 0.0;
  c.min_depth_points = 0;
  return c;
}

template <class P>
std::vector<disc::mask_verdict> verdicts_of(const P& policy, const std::vector<std::int32_t>& l,
                                            std::uint32_t count, const disc::mask_filter_config& c,
                                            const std::vector<float>& depth_host,
                                            const std::vector<float>& conf = {}) {
  auto labels = disc_test::on(policy, l);
  auto depth = disc_test::on(policy, depth_host);
  auto confidence = disc_test::on(policy, conf);
  auto masks = disc::frame_masks::from_labels(labels.view(), count, W, H, confidence.view());
  auto r =
      disc::filter_masks(policy, camera(), disc::depth_view::metres(depth.view(), W, H), masks, c);
  const auto verdicts = r.host_verdicts(policy);
  REQUIRE(verdicts.size() == count);
  // The kept list written on the device agrees with the verdicts.
  std::vector<std::uint32_t> kept;
  for (std::uint32_t k = 0; k < count; ++k)
    if (verdicts[k] == disc::mask_verdict::kept) kept.push_back(k);
  REQUIRE(r.kept_count == kept.size());
  REQUIRE(disc::to_host(policy, r.kept) == kept);
  return verdicts;
}

}  // namespace geometry_mask_filter_test

TEMPLATE_TEST_CASE("mask statistics match brute force", "[geometry]", DISC_TEST_POLICIES) {
  using namespace geometry_mask_filter_test;
  auto policy = disc_test::make_policy<TestType>();
  auto l = disc_test::random_integers<std::int32_t>(W * H, 7, 0, 5);
  rect(l, 2, 2, 9, 7, 3);  // a long run
  std::vector<float> d(W * H, 1.5f);
  for (std::size_t i = 0; i < d.size(); i += 3)
    d[i] = 0.0f;
  d[5] = std::numeric_limits<float>::quiet_NaN();
  auto labels = disc_test::on(policy, l);
  auto depth = disc_test::on(policy, d);
  auto stats = disc::to_host(
      policy, disc::compute_mask_stats(policy, camera(), disc::depth_view::metres(depth, W, H),
                                       disc::frame_masks::from_labels(labels, 5, W, H)));
  REQUIRE(stats.size() == 5);
  for (int k = 0; k < 5; ++k) {
    disc::mask_stats want;
    for (int i = 0; i < W * H; ++i) {
      if (l[static_cast<std::size_t>(i)] != k + 1) continue;
      ++want.area;
      want.depth_points += d[static_cast<std::size_t>(i)] > 0;  // NaN compares false
      want.u_min = std::min(want.u_min, i % W);
      want.u_max = std::max(want.u_max, i % W);
      want.v_min = std::min(want.v_min, i / W);
      want.v_max = std::max(want.v_max, i / W);
    }
    const auto& s = stats[static_cast<std::size_t>(k)];
    CHECK(s.area == want.area);
    CHECK(s.depth_points == want.depth_points);
    CHECK(s.u_min == want.u_min);
    CHECK(s.u_max == want.u_max);
    CHECK(s.v_min == want.v_min);
    CHECK(s.v_max == want.v_max);
  }
}

TEMPLATE_TEST_CASE("mask filters at their boundaries", "[geometry]", DISC_TEST_POLICIES) {
  using namespace geometry_mask_filter_test;
  using V = disc::mask_verdict;
  auto policy = disc_test::make_policy<TestType>();
  const std::vector<float> full(W * H, 2.0f);
  std::vector<std::int32_t> l(W * H, 0);
  SECTION("confidence >= min_confidence") {
    rect(l, 0, 0, 5, 5, 1);
    rect(l, 10, 0, 15, 5, 2);
    auto c = permissive();
    c.min_confidence = 0.2f;
    auto v = verdicts_of(policy, l, 3, c, full, {0.2f, std::nextafter(0.2f, 0.0f), NAN});
    CHECK(v == std::vector<V>{V::kept, V::low_confidence, V::low_confidence});
  }
  SECTION("area >= min_area; empty masks are small") {
    rect(l, 0, 0, 5, 5, 1);    // 25
    rect(l, 10, 0, 14, 6, 2);  // 24
    auto c = permissive();
    c.min_area = 25;
    CHECK(verdicts_of(policy, l, 3, c, full)
          == std::vector<V>{V::kept, V::small_area, V::small_area});
    CHECK(verdicts_of(policy, l, 3, permissive(), full)[2] == V::small_area);
  }
  SECTION("aspect ratio <= max_aspect_ratio, off by default") {
    rect(l, 0, 0, 5, 1, 1);    // 5 x 1
    rect(l, 0, 2, 6, 3, 2);    // 6 x 1
    rect(l, 10, 0, 11, 6, 3);  // 1 x 6
    auto c = permissive();
    CHECK(verdicts_of(policy, l, 3, c, full) == std::vector<V>{V::kept, V::kept, V::kept});
    c.max_aspect_ratio = 5.0;
    CHECK(verdicts_of(policy, l, 3, c, full)
          == std::vector<V>{V::kept, V::extreme_aspect, V::extreme_aspect});
  }
  SECTION("valid depth points >= min_depth_points") {
    rect(l, 0, 0, 5, 4, 1);    // 20 pixels
    rect(l, 10, 0, 15, 4, 2);  // 20 pixels
    std::vector<float> d = full;
    for (int i = 0; i < 4; ++i)
      d[static_cast<std::size_t>(i)] = 0.0f;  // mask 1: 16 valid
    for (int i = 0; i < 5; ++i)
      d[static_cast<std::size_t>(10 + i)] = 0.0f;  // mask 2: 15 valid
    auto c = permissive();
    c.min_depth_points = 16;
    CHECK(verdicts_of(policy, l, 2, c, d) == std::vector<V>{V::kept, V::few_depth_points});
  }
  SECTION("defaults are ConceptGraphs'; the first failing rule is reported") {
    disc::mask_filter_config c;
    CHECK(c.min_confidence == 0.2f);
    CHECK(c.min_area == 25);
    CHECK(c.max_bbox_ratio == 1.0);
    CHECK(c.max_aspect_ratio == 0.0);
    CHECK(c.min_depth_points == 16);
    rect(l, 0, 0, 5, 4, 1);  // area 20: small, and too few points
    rect(l, 10, 0, 20, 10, 2);
    auto v = verdicts_of(policy, l, 2, c, full, {0.1f, 0.5f});
    CHECK(v == std::vector<V>{V::low_confidence, V::kept});
    CHECK(std::string(disc::to_string(V::few_depth_points)) == "few_depth_points");
  }
}

TEMPLATE_TEST_CASE("bbox ratio and segments of a binary stack", "[geometry]", DISC_TEST_POLICIES) {
  using namespace geometry_mask_filter_test;
  using V = disc::mask_verdict;
  auto policy = disc_test::make_policy<TestType>();
  std::vector<std::uint8_t> stack;
  for (auto m : {box(0, 0, 10, 10), box(0, 0, 11, 10), box(5, 5, 6, 6), box(0, 0, 20, 10)})
    stack.insert(stack.end(), m.begin(), m.end());
  const std::vector<float> full(W * H, 2.0f);
  auto bin = disc_test::on(policy, stack);
  auto depth = disc_test::on(policy, full);
  auto c = permissive();
  c.max_bbox_ratio = 0.5;  // 100 of 200 pixels
  auto r = disc::filter_masks(policy, camera(), disc::depth_view::metres(depth, W, H),
                              disc::frame_masks::from_binary(bin, 4, W, H), c);
  CHECK(r.host_verdicts(policy) == std::vector<V>{V::kept, V::large_bbox, V::kept, V::large_bbox});
  CHECK(r.kept_count == 2);
  auto kept = disc::to_host(policy, r.kept);
  CHECK(kept[0] == 0);
  CHECK(kept[1] == 2);
  const auto none = disc::mask_filter_result<disc::memory_space_t<TestType>>::no_segment;
  CHECK(disc::to_host(policy, r.segment_of_mask) == std::vector<std::uint32_t>{0, none, 1, none});
  c.max_bbox_ratio = 1.0;
  r = disc::filter_masks(policy, camera(), disc::depth_view::metres(depth, W, H),
                         disc::frame_masks::from_binary(bin, 4, W, H), c);
  CHECK(r.kept_count == 4);
}

TEMPLATE_TEST_CASE("mask inputs are checked", "[geometry]", DISC_TEST_POLICIES) {
  using namespace geometry_mask_filter_test;
  auto policy = disc_test::make_policy<TestType>();
  std::vector<std::int32_t> l(W * H, 0);
  const std::vector<float> full(W * H, 2.0f);
  auto depth = disc_test::on(policy, full);
  auto dv = disc::depth_view::metres(depth, W, H);
  auto run = [&](const std::vector<std::int32_t>& lab, std::uint32_t n, disc::pinhole_camera cam,
                 std::vector<float> conf = {}) {
    auto labels = disc_test::on(policy, lab);
    auto cf = disc_test::on(policy, conf);
    disc::filter_masks(policy, cam, dv, disc::frame_masks::from_labels(labels, n, W, H, cf));
  };
  disc_test::require_disc_error(
      [&] {
        run(l, 2, {0.0f, 1.0f, 0, 0, W, H});
      },
      "disc::filter_masks: camera focal lengths");
  disc_test::require_disc_error([&] { run(l, 2, {NAN, 1.0f, 0, 0, W, H}); }, "focal lengths");
  disc_test::require_disc_error(
      [&] {
        run(l, 2, {1.0f, 1.0f, 0, 0, W + 1, H});
      },
      "depth is 20 x 10 but the camera is 21 x 10");
  disc_test::require_disc_error(
      [&] {
        run({1, 2, 3}, 2, camera());
      },
      "labels has 3 values but the image has 200 pixels");
  disc_test::require_disc_error([&] { run(l, 2, camera(), {0.5f}); },
                                "confidence has 1 values but there are 2 masks");
  l[7] = 3;
  disc_test::require_disc_error([&] { run(l, 2, camera()); }, "1 labels lie outside [0, 2]");
  l[7] = -1;
  disc_test::require_disc_error([&] { run(l, 2, camera()); }, "outside");
  std::vector<std::uint8_t> stack(W * H, 1);
  auto bin = disc_test::on(policy, stack);
  disc_test::require_disc_error(
      [&] {
        disc::filter_masks(policy, camera(), dv, disc::frame_masks::from_binary(bin, 2, W, H));
      },
      "binary masks have 200 bytes but 2 masks of 20 x 10 need 400");
  auto cfg = disc::mask_filter_config{};
  cfg.max_bbox_ratio = NAN;
  auto labels = disc_test::on(policy, std::vector<std::int32_t>(W * H, 0));
  disc_test::require_disc_error(
      [&] {
        disc::filter_masks(policy, camera(), dv, disc::frame_masks::from_labels(labels, 1, W, H),
                           cfg);
      },
      "NaN");
#if DISC_HAS_CUDA
  if constexpr (disc::is_cuda_policy_v<TestType>) {
    std::vector<std::int32_t> host_labels(W * H, 0);
    disc_test::require_disc_error(
        [&] {
          disc::filter_masks(policy, camera(), dv,
                             disc::frame_masks::from_labels(host_labels, 1, W, H));
        },
        "labels is in host memory");
  }
#endif
}

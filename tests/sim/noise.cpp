// disc::sim::add_sensor_noise: statistics of each part of the model (axial noise, quantisation,
// edge holes, flying pixels, dropouts, range), determinism per (seed, frame), parity, errors.
#include "../support/test_support.hpp"

#include <disc/sim.hpp>

#include <cmath>
#include <vector>

namespace sim_noise_test {

constexpr int W = 320, H = 240;
inline disc::pinhole_camera camera() {
  return {300.0f, 300.0f, 159.5f, 119.5f, W, H};
}

/// Only the parts the test names are on.
inline disc::sim::noise_config quiet() {
  disc::sim::noise_config c;
  c.sigma_base = c.sigma_quadratic = 0;
  c.disparity_step = 0;
  c.edge_hole_probability = c.flying_pixel_probability = c.dropout_probability = 0;
  c.min_depth = 0;
  c.max_depth = 100;
  return c;
}

template <class P>
std::vector<float> noisy(const P& policy, const std::vector<float>& clean,
                         const disc::sim::noise_config& c, std::uint64_t frame) {
  auto in = disc_test::on(policy, clean);
  return disc::to_host(policy, disc::sim::add_sensor_noise(policy, camera(), in.view(), c, frame));
}

/// Left half at `near`, right half at `far`.
inline std::vector<float> step_image(float near, float far) {
  std::vector<float> d(static_cast<std::size_t>(W * H));
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u)
      d[static_cast<std::size_t>(v * W + u)] = u < W / 2 ? near : far;
  return d;
}

}  // namespace sim_noise_test

TEMPLATE_TEST_CASE("sim noise: axial noise has the model's mean and deviation", "[sim][noise]",
                   DISC_TEST_POLICIES) {
  using namespace sim_noise_test;
  const auto policy = disc_test::make_policy<TestType>();
  for (float z0 : {0.8f, 2.0f, 4.5f}) {
    auto c = quiet();
    c.sigma_base = 0.0012f;
    c.sigma_quadratic = 0.0019f;
    c.seed = 3;
    const auto out = noisy(policy, std::vector<float>(W * H, z0), c, 0);
    const double sigma = 0.0012 + 0.0019 * (z0 - 0.4) * (z0 - 0.4);
    double sum = 0, sq = 0, worst = 0;
    for (float z : out) {
      sum += z - z0;
      sq += (z - z0) * (z - z0);
      worst = std::max(worst, std::abs(double(z) - z0));
    }
    const double n = out.size(), mean = sum / n, sd = std::sqrt(sq / n - mean * mean);
    INFO("depth " << z0 << " mean " << mean << " sd " << sd << " model " << sigma);
    CHECK(std::abs(mean) < 4 * sigma / std::sqrt(n));
    CHECK(sd == Approx(sigma).epsilon(0.02));
    CHECK(worst <= 3.47 * sigma + 1e-6);  // four bounded uniforms
  }
}

TEMPLATE_TEST_CASE("sim noise: disparity quantisation", "[sim][noise]", DISC_TEST_POLICIES) {
  using namespace sim_noise_test;
  const auto policy = disc_test::make_policy<TestType>();
  auto c = quiet();
  c.disparity_step = 0.125f;
  std::vector<float> clean(W * H);
  for (std::size_t i = 0; i < clean.size(); ++i)
    clean[i] = 0.5f + 6.0f * static_cast<float>(i) / static_cast<float>(clean.size());
  const auto out = noisy(policy, clean, c, 0);
  const double fb = 300.0 * 0.075;
  for (std::size_t i = 0; i < out.size(); i += 7) {
    const double levels = fb / out[i] / 0.125;  // a whole number of disparity steps
    REQUIRE(std::abs(levels - std::round(levels)) < 1e-3);
    REQUIRE(std::abs(fb / out[i] - fb / clean[i]) <= 0.0625 + 1e-4);  // half a step
  }
}

TEMPLATE_TEST_CASE("sim noise: holes and flying pixels at depth edges, dropouts, range",
                   "[sim][noise]", DISC_TEST_POLICIES) {
  using namespace sim_noise_test;
  const auto policy = disc_test::make_policy<TestType>();
  const auto clean = step_image(1.0f, 3.0f);
  SECTION("edge holes only at the edge, at the configured rate") {
    auto c = quiet();
    c.edge_hole_probability = 0.5f;
    const auto out = noisy(policy, clean, c, 1);
    std::size_t holes = 0, edges = 0;
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        const float z = out[static_cast<std::size_t>(v * W + u)];
        const bool edge = u == W / 2 - 1 || u == W / 2;
        if (!edge) REQUIRE(z == clean[static_cast<std::size_t>(v * W + u)]);
        edges += edge;
        holes += edge && z == 0;
      }
    const double rate = double(holes) / edges, se = std::sqrt(0.25 / edges);
    CHECK(std::abs(rate - 0.5) < 4 * se);
  }
  SECTION("flying pixels lie between the two surfaces, on the near side only") {
    auto c = quiet();
    c.flying_pixel_probability = 1.0f;
    const auto out = noisy(policy, clean, c, 2);
    std::size_t moved = 0;
    for (int v = 0; v < H; ++v) {
      const float near = out[static_cast<std::size_t>(v * W + W / 2 - 1)],
                  far = out[static_cast<std::size_t>(v * W + W / 2)];
      REQUIRE(near >= 1.0f);
      REQUIRE(near <= 3.0f);
      REQUIRE(far == 3.0f);  // its jump is to a nearer neighbour
      moved += near > 1.0f;
    }
    CHECK(moved > H * 9 / 10);
  }
  SECTION("a missing neighbour makes an edge; dropouts and range limits") {
    auto img = std::vector<float>(W * H, 2.0f);
    img[static_cast<std::size_t>(100 * W + 100)] = 0;
    auto c = quiet();
    c.edge_hole_probability = 1.0f;
    auto out = noisy(policy, img, c, 0);
    CHECK(out[static_cast<std::size_t>(100 * W + 101)] == 0.0f);
    CHECK(out[static_cast<std::size_t>(99 * W + 100)] == 0.0f);
    CHECK(out[static_cast<std::size_t>(100 * W + 102)] == 2.0f);
    c = quiet();
    c.dropout_probability = 0.1f;
    out = noisy(policy, std::vector<float>(W * H, 2.0f), c, 5);
    std::size_t drops = 0;
    for (float z : out)
      drops += z == 0;
    CHECK(std::abs(double(drops) / out.size() - 0.1) < 4 * std::sqrt(0.09 / out.size()));
    c = quiet();
    c.min_depth = 1.5f;
    c.max_depth = 2.5f;
    out = noisy(policy, clean, c, 0);
    for (int u = 0; u < W; ++u)
      REQUIRE(out[static_cast<std::size_t>(u)] == 0.0f);  // 1 m and 3 m
  }
}

TEMPLATE_TEST_CASE("sim noise: surface_deviation_bound holds every measurement of a surface",
                   "[sim][noise]", DISC_TEST_POLICIES) {
  using namespace sim_noise_test;
  const auto policy = disc_test::make_policy<TestType>();
  const float fx = camera().fx;
  SECTION("axial noise and quantisation stay inside it, and reach near it") {
    disc::sim::noise_config c;  // the defaults, with no edge artifacts
    c.edge_hole_probability = c.flying_pixel_probability = 0;
    c.seed = 11;
    std::vector<float> clean(W * H);
    for (std::size_t i = 0; i < clean.size(); ++i)  // rows of one depth: no edges
      clean[i] = 0.8f + 7.0f * static_cast<float>(i / W) / float(H);
    const auto out = noisy(policy, clean, c, 4);
    double worst = 0;  // the largest deviation as a share of the bound
    std::size_t measured = 0;
    for (std::size_t i = 0; i < out.size(); ++i) {
      if (out[i] == 0) continue;  // a dropout
      ++measured;
      const double share =
          std::abs(double(out[i]) - clean[i]) / c.surface_deviation_bound(clean[i], fx);
      INFO("pixel " << i << " clean " << clean[i] << " measured " << out[i]);
      REQUIRE(share <= 1.0);
      worst = std::max(worst, share);
    }
    CHECK(measured > out.size() * 99 / 100);
    CHECK(worst > 0.5);  // not a vacuous bound
  }
  SECTION("flying pixels land outside it") {
    auto c = quiet();
    c.flying_pixel_probability = 1.0f;
    const auto clean = step_image(1.0f, 3.0f);
    const auto out = noisy(policy, clean, c, 2);
    std::size_t outside = 0;
    for (int v = 0; v < H; ++v) {
      const auto i = static_cast<std::size_t>(v * W + W / 2 - 1);
      outside += std::abs(out[i] - clean[i]) > c.surface_deviation_bound(clean[i], fx);
      const auto j = i + 1;  // the far side does not fly
      REQUIRE(std::abs(out[j] - clean[j]) <= c.surface_deviation_bound(clean[j], fx));
    }
    CHECK(outside > H * 9 / 10);
  }
}

TEMPLATE_TEST_CASE("sim noise: a function of (seed, frame), identical on both backends",
                   "[sim][noise]", DISC_TEST_POLICIES) {
  using namespace sim_noise_test;
  const auto policy = disc_test::make_policy<TestType>();
  // A rendered frame with the default model.
  disc::sim::scene_config sc{1, 2, 15, 4};
  const auto s = disc::sim::generate_scene(sc);
  const auto traj = disc::sim::make_trajectory(s);
  const auto rs = disc::sim::make_render_scene(policy, s);
  auto f = disc::sim::render(policy, rs, camera(), traj.poses[traj.poses.size() / 2]);
  const disc::sim::noise_config c;
  const auto a =
      disc::to_host(policy, disc::sim::add_sensor_noise(policy, camera(), f.depth.view(), c, 7));
  const auto b =
      disc::to_host(policy, disc::sim::add_sensor_noise(policy, camera(), f.depth.view(), c, 7));
  const auto other =
      disc::to_host(policy, disc::sim::add_sensor_noise(policy, camera(), f.depth.view(), c, 8));
  REQUIRE(a == b);
  CHECK(a != other);
  const auto hs = disc::sim::make_render_scene(disc::host{}, s);
  auto hf = disc::sim::render(disc::host{}, hs, camera(), traj.poses[traj.poses.size() / 2]);
  const auto h = disc::to_host(
      disc::host{}, disc::sim::add_sensor_noise(disc::host{}, camera(), hf.depth.view(), c, 7));
  REQUIRE(a == h);
  std::size_t holes = 0;
  for (float z : a)
    holes += z == 0;
  CHECK(holes > 0);
  CHECK(holes < a.size() / 10);
}

TEMPLATE_TEST_CASE("sim noise: errors", "[sim][noise]", DISC_TEST_POLICIES) {
  using namespace sim_noise_test;
  const auto policy = disc_test::make_policy<TestType>();
  auto img = disc_test::on(policy, std::vector<float>(W * H, 1.0f));
  disc::buffer<float, disc::memory_space_t<TestType>> out(policy, W * H), small(policy, 5);
  disc::sim::noise_config c;
  disc_test::require_disc_error(
      [&] { disc::sim::add_sensor_noise(policy, camera(), img.view(), img.view(), c, 0); },
      "overlaps");
  disc_test::require_disc_error(
      [&] { disc::sim::add_sensor_noise(policy, camera(), img.view(), small.view(), c, 0); },
      "clean and out have 76800 and 5");
  c.edge_hole_probability = 1.5f;
  disc_test::require_disc_error(
      [&] { disc::sim::add_sensor_noise(policy, camera(), img.view(), out.view(), c, 0); },
      "probabilities");
  c = {};
  c.sigma_base = std::nanf("");
  disc_test::require_disc_error(
      [&] { disc::sim::add_sensor_noise(policy, camera(), img.view(), out.view(), c, 0); },
      "finite");
  c = {};
  c.max_depth = 0.1f;
  disc_test::require_disc_error(
      [&] { disc::sim::add_sensor_noise(policy, camera(), img.view(), out.view(), c, 0); },
      "max_depth");
}

// The optional colour: per-mask mean colours against brute force on both mask forms, and the
// instance colour through integration (pixel-weighted mean, frames without colour change
// nothing, merges), persistence (version 2 files hold it, version 1 files load without it) and
// the observed-colour PLY export.
#include "old_formats.hpp"
#include "scene_support.hpp"

#include <disc/map/detail/segment_colour.hpp>
#include <disc/map/serialize.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace map_colour_test {

/// Mean colour and pixel count of mask m by brute force over the pixels.
struct expected_colour {
  double sum[3] = {0, 0, 0};
  std::uint64_t pixels = 0;
};

std::vector<expected_colour> brute_force(const std::vector<std::int32_t>& labels,
                                         const std::vector<std::uint8_t>& binary,
                                         std::uint32_t count, const std::vector<std::uint8_t>& rgb,
                                         std::size_t pixels) {
  std::vector<expected_colour> out(count);
  for (std::uint32_t m = 0; m < count; ++m)
    for (std::size_t p = 0; p < pixels; ++p) {
      const bool in = labels.empty() ? binary[m * pixels + p] != 0
                                     : labels[p] == static_cast<std::int32_t>(m + 1);
      if (!in) continue;
      for (int c = 0; c < 3; ++c)
        out[m].sum[c] += rgb[p * 3 + static_cast<std::size_t>(c)];
      ++out[m].pixels;
    }
  return out;
}

std::vector<std::uint8_t> uniform_colour(std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  std::vector<std::uint8_t> out;
  for (int i = 0; i < map_scene_test::W * map_scene_test::H; ++i)
    out.insert(out.end(), {r, g, b});
  return out;
}

}  // namespace map_colour_test

TEMPLATE_TEST_CASE("segment colours equal the masks' mean colours", "[map][colour]",
                   DISC_TEST_POLICIES) {
  using namespace map_colour_test;
  const auto policy = disc_test::make_policy<TestType>();
  constexpr int w = 37, h = 23;
  constexpr std::uint32_t count = 6;  // mask 4 stays empty
  const std::size_t pixels = w * h;
  const auto rgb = disc_test::random_integers<int>(pixels * 3, 11, 0, 255);
  std::vector<std::uint8_t> rgb8(rgb.begin(), rgb.end());
  auto labels = disc_test::random_integers<std::int32_t>(pixels, 12, 0, count);
  for (auto& l : labels)
    l = l == 5 ? 0 : l;
  const auto bits = disc_test::random_integers<int>(pixels * count, 13, 0, 1);
  std::vector<std::uint8_t> binary(bits.begin(), bits.end());
  const std::vector<std::uint32_t> nodes{5, 0, 2, 4, 2};  // any masks, repeats allowed
  const auto rgb_dev = disc::to_buffer(policy, rgb8);
  const auto nodes_dev = disc::to_buffer(policy, nodes);
  const auto labels_dev = disc::to_buffer(policy, labels);
  const auto binary_dev = disc::to_buffer(policy, binary);
  for (const bool stack : {false, true}) {
    const auto masks = stack ? disc::frame_masks::from_binary(binary_dev, count, w, h)
                             : disc::frame_masks::from_labels(labels_dev, count, w, h);
    const auto want =
        brute_force(stack ? std::vector<std::int32_t>{} : labels, binary, count, rgb8, pixels);
    disc::buffer<float, disc::memory_space_t<TestType>> rows, weights;
    disc::detail::segment_colours(policy, masks, rgb_dev.view(), nodes_dev.view(), rows, weights);
    const auto r = disc::to_host(policy, rows), wt = disc::to_host(policy, weights);
    for (std::size_t j = 0; j < nodes.size(); ++j) {
      const auto& e = want[nodes[j]];
      REQUIRE(wt[j] == static_cast<float>(e.pixels));
      for (int c = 0; c < 3; ++c) {
        const float expect =
            e.pixels ? static_cast<float>(e.sum[c] / (255.0 * static_cast<double>(e.pixels))) : 0;
        REQUIRE(r[j * 3 + static_cast<std::size_t>(c)] == expect);
      }
    }
    disc::detail::segment_colours(policy, masks, {}, nodes_dev.view(), rows, weights);
    for (float v : disc::to_host(policy, weights))
      REQUIRE(v == 0.0f);
  }
}

TEMPLATE_TEST_CASE("instance colour is the pixel-weighted mean of its coloured views",
                   "[map][colour]", DISC_TEST_POLICIES) {
  using namespace map_scene_test;
  using namespace map_colour_test;
  const auto policy = disc_test::make_policy<TestType>();
  const std::vector<box_object> boxes{{{-0.3f, -0.2f, 0.0f}, {0.3f, 0.2f, 0.4f}, 1}};
  const feature_model dino(51, 1), clip(52, 1);
  disc::mapper<TestType> m(policy, small_config(), channels, channels);
  const Eigen::Matrix4f poses[3] = {look_at({-0.5f, -1.5f, 0.8f}, {0, 0, 0.2f}),
                                    look_at({0.0f, -1.6f, 0.9f}, {0, 0, 0.2f}),
                                    look_at({0.5f, -1.5f, 0.8f}, {0, 0, 0.2f})};
  const std::uint8_t colours[3][3] = {{200, 10, 10}, {0, 0, 0}, {10, 200, 40}};
  double sum[3] = {0, 0, 0}, weight = 0;
  for (std::size_t k = 0; k < 3; ++k) {
    const auto f = make_frame(
        policy, boxes, poses[k], dino, clip, 1, [](int, int, int) { return 1; }, 90 + k);
    auto in = f.input();
    const auto rgb =
        disc::to_buffer(policy, uniform_colour(colours[k][0], colours[k][1], colours[k][2]));
    if (k != 1) in.colour = rgb.view();  // frame 1 has no colour image
    const auto st = m.integrate(in);
    REQUIRE(st.instances == 1);
    if (k == 1) continue;
    const auto labels = disc::to_host(policy, f.labels);
    const double pixels =
        static_cast<double>(std::count(labels.begin(), labels.end(), std::int32_t{1}));
    for (int c = 0; c < 3; ++c)
      sum[c] += pixels * colours[k][c] / 255.0;
    weight += pixels;
  }
  const auto rows = disc::to_host(policy, m.map().colour().features());
  const auto w = disc::to_host(policy, m.map().colour().weight());
  REQUIRE(w[0] == Approx(weight).epsilon(1e-6));
  for (int c = 0; c < 3; ++c)
    REQUIRE(rows[static_cast<std::size_t>(c)] == Approx(sum[c] / weight).epsilon(1e-5));
  disc_test::require_disc_error(
      [&] {
        auto in = make_frame(
                      policy, boxes, poses[0], dino, clip, 1, [](int, int, int) { return 1; }, 1)
                      .input();
        const auto short_rgb = disc::to_buffer(policy, std::vector<std::uint8_t>(10, 0));
        in.colour = short_rgb.view();
        m.integrate(in);
      },
      "the colour image has 10 bytes");
}

TEMPLATE_TEST_CASE("colour survives save and load; version 1 files load without it",
                   "[map][colour]", DISC_TEST_POLICIES) {
  using namespace map_scene_test;
  using namespace map_colour_test;
  const auto policy = disc_test::make_policy<TestType>();
  const std::vector<box_object> boxes{{{-0.3f, -0.2f, 0.0f}, {0.3f, 0.2f, 0.4f}, 1},
                                      {{0.6f, -0.2f, 0.0f}, {0.9f, 0.2f, 0.3f}, 2}};
  const feature_model dino(61, 2), clip(62, 2);
  disc::mapper<TestType> m(policy, small_config(), channels, channels);
  const auto f = make_frame(
      policy, boxes, look_at({0.3f, -2.0f, 1.0f}, {0.3f, 0, 0.2f}), dino, clip, 2,
      [](int id, int, int) { return id; }, 5);
  auto in = f.input();
  const auto rgb = disc::to_buffer(policy, uniform_colour(30, 60, 90));
  in.colour = rgb.view();
  m.integrate(in);
  REQUIRE(m.map().alive_count() == 2);
  const auto file = std::filesystem::temp_directory_path() / "disc_colour_test.discmap";
  disc::save_map(policy, m.map(), m.frames(), file);
  const auto back = disc::load_map(policy, file);
  REQUIRE(disc::to_host(policy, back.map.colour().features())
          == disc::to_host(policy, m.map().colour().features()));
  REQUIRE(disc::to_host(policy, back.map.colour().weight())
          == disc::to_host(policy, m.map().colour().weight()));
  // The same map as version 1 wrote it: no hits, no colour bank, the hash over the rest.
  std::ifstream is(file, std::ios::binary);
  const auto bytes = map_old_formats::as_version({std::istreambuf_iterator<char>(is), {}}, 1);
  std::ofstream(file, std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  const auto old = disc::load_map(policy, file);
  REQUIRE(old.map.alive_count() == 2);
  REQUIRE(disc::to_host(policy, old.map.clip().features())
          == disc::to_host(policy, m.map().clip().features()));
  for (float v : disc::to_host(policy, old.map.colour().weight()))
    REQUIRE(v == 0.0f);
  // The observed-colour export writes the instances' colours.
  const auto ply = std::filesystem::temp_directory_path() / "disc_colour_test.ply";
  disc::export_map_ply(policy, m.map(), ply, disc::map_colouring::observed);
  const auto cloud = disc::io::read_ply(ply);
  const auto* red = cloud.property("red");
  const auto* blue = cloud.property("blue");
  REQUIRE(red != nullptr);
  REQUIRE(blue != nullptr);
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    REQUIRE((*red)[i] == 30.0f);
    REQUIRE((*blue)[i] == 90.0f);
  }
  std::filesystem::remove(file);
  std::filesystem::remove(ply);
}

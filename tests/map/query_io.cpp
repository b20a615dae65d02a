// Queries (ranking, labels, voxel index, points, boxes, heat map scores), save/load round trips,
// rejection of truncated and corrupt map files, and PLY export, on a mapped three-box scene.
#include "scene_support.hpp"

#include <disc/io/point_cloud.hpp>
#include <disc/map/query.hpp>
#include <disc/map/serialize.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>

namespace map_query_io_test {
using namespace map_scene_test;

inline const std::vector<box_object>& boxes() {
  static const std::vector<box_object> b{{{-0.9f, -0.2f, 0.0f}, {-0.4f, 0.2f, 0.4f}, 1},
                                         {{-0.2f, -0.2f, 0.0f}, {0.2f, 0.2f, 0.5f}, 2},
                                         {{0.4f, -0.2f, 0.0f}, {0.9f, 0.2f, 0.3f}, 3}};
  return b;
}

/// A mapper after four views of the three boxes; object k's instance is `instance_of[k]`.
template <class P>
disc::mapper<P> mapped(const P& policy, const feature_model& dino, const feature_model& clip) {
  disc::mapper<P> m(policy, small_config(), channels, channels);
  for (int k = 0; k < 4; ++k) {
    const float a = -0.3f + 0.2f * static_cast<float>(k);
    const auto pose = look_at({2.0f * std::sin(a), -2.0f * std::cos(a), 1.0f}, {0.0f, 0.0f, 0.2f});
    const auto f = make_frame(
        policy, boxes(), pose, dino, clip, 3, [](int id, int, int) { return id; },
        60 + static_cast<std::uint64_t>(k));
    m.integrate(f.input());
  }
  return m;
}

inline std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("disc_test_" + name);
}

}  // namespace map_query_io_test

using namespace map_query_io_test;

TEMPLATE_TEST_CASE("queries find the right instances", "[map]", DISC_TEST_POLICIES) {
  const auto policy = disc_test::make_policy<TestType>();
  const feature_model dino(21, 3), clip(22, 3);
  const auto m = mapped(policy, dino, clip);
  REQUIRE(m.map().alive_count() == 3);
  // The instance at each box's top centre.
  const disc::voxel_index index(policy, m.map());
  std::vector<disc::vec3f> probes;
  for (const auto& b : boxes())  // the front face's centre (which voxel row it rounds into varies)
    for (float dy : {-0.005f, 0.005f})
      probes.push_back({0.5f * (b.lo.x + b.hi.x), b.lo.y + dy, 0.5f * (b.lo.z + b.hi.z)});
  probes.push_back({5.0f, 5.0f, 5.0f});  // empty space
  probes.push_back({std::numeric_limits<float>::quiet_NaN(), 0, 0});
  const auto at =
      disc::to_host(policy, disc::instance_at(policy, index, disc_test::on(policy, probes)));
  const auto none = disc::instance_record::none;
  REQUIRE(at[6] == none);
  REQUIRE(at[7] == none);
  std::vector<std::uint32_t> instance_of(4);
  for (std::size_t k = 0; k < 3; ++k) {
    const std::uint32_t a = at[2 * k], b = at[2 * k + 1];

    REQUIRE((a != none || b != none));
    REQUIRE((a == none || b == none || a == b));
    instance_of[k + 1] = a != none ? a : b;
  }
  REQUIRE(std::set<std::uint32_t>(instance_of.begin() + 1, instance_of.end()).size() == 3);
  // Text = the objects' CLIP directions: each query ranks its own object first.
  std::vector<float> text;
  for (int k = 1; k <= 3; ++k)
    text.insert(text.end(), clip.direction[static_cast<std::size_t>(k)].begin(),
                clip.direction[static_cast<std::size_t>(k)].end());
  auto tv = disc_test::on(policy, text);
  const auto r = disc::rank_instances(policy, m.map(), tv.view(), 2);
  const auto ids = disc::to_host(policy, r.ids);
  for (int k = 0; k < 3; ++k)
    REQUIRE(ids[static_cast<std::size_t>(2 * k)] == instance_of[static_cast<std::size_t>(k + 1)]);
  // Labels, then with class 0 excluded.
  auto [best, score] = disc::label_instances(policy, m.map(), tv.view());
  auto bh = disc::to_host(policy, best);
  for (int k = 0; k < 3; ++k)
    REQUIRE(bh[instance_of[static_cast<std::size_t>(k + 1)]] == static_cast<std::uint32_t>(k));
  auto excl = disc_test::on(policy, std::vector<std::uint8_t>{1, 0, 0});
  auto [best2, score2] = disc::label_instances(policy, m.map(), tv.view(), excl.view());
  REQUIRE(disc::to_host(policy, best2)[instance_of[1]] != 0u);
  // Heat map: every voxel of object 2 scores its owner's cosine with text 2.
  const auto vs = disc::to_host(
      policy, disc::voxel_scores(policy, m.map(), index,
                                 disc::view<const float>(tv.view().subview(channels, channels))));
  REQUIRE(vs.size() == index.size());
  // Each voxel scores the best cosine of its owners' CLIP features with text 2, recomputed here.
  const auto feats = disc::to_host(policy, m.map().clip().features());
  const auto starts = disc::to_host(policy, index.starts()),
             owners = disc::to_host(policy, index.owners());
  for (std::size_t r = 0; r < vs.size(); ++r) {
    double best = -2;
    for (std::uint32_t j = starts[r]; j < starts[r + 1]; ++j) {
      double ab = 0, aa = 0, bb = 0;
      for (std::uint32_t c = 0; c < channels; ++c) {
        const double a = feats[owners[j] * channels + c], b = text[channels + c];
        ab += a * b;
        aa += a * a;
        bb += b * b;
      }
      best = std::max(best, ab / std::sqrt(aa * bb));
    }
    REQUIRE(vs[r] == Approx(best).margin(1e-4));
  }
  // Boxes.
  const auto in = disc::to_host(
      policy, disc::instances_in_box(policy, m.map(), {{-0.1f, -0.1f, 0.1f}, {0.1f, 0.1f, 0.2f}}));
  REQUIRE(in == std::vector<std::uint32_t>{instance_of[2]});
  disc_test::require_disc_error(
      [&] {
        (void)disc::instances_in_box(policy, m.map(), {{1, 0, 0}, {0, 1, 1}});
      },
      "min <= max");
  disc_test::require_disc_error(
      [&] { (void)disc::rank_instances(policy, m.map(), tv.view().first(5), 1); },
      "not a multiple");
}

TEMPLATE_TEST_CASE("save and load round-trip exactly; corrupt files are rejected", "[map]",
                   DISC_TEST_POLICIES) {
  const auto policy = disc_test::make_policy<TestType>();
  const feature_model dino(23, 3), clip(24, 3);
  const auto m = mapped(policy, dino, clip);
  const auto file = temp_file("roundtrip.discmap");
  disc::save_map(policy, m.map(), m.frames(), file);
  const auto back = disc::load_map(policy, file);
  REQUIRE(back.frames == m.frames());
  REQUIRE(back.map.size() == m.map().size());
  REQUIRE(back.map.alive_count() == m.map().alive_count());
  REQUIRE(back.map.voxel_count() == m.map().voxel_count());
  for (std::uint32_t i = 0; i < m.map().size(); ++i) {
    const auto a = m.map().record(policy, i), b = back.map.record(policy, i);
    REQUIRE(a.alive == b.alive);
    REQUIRE(a.observations == b.observations);
    REQUIRE(a.parent == b.parent);
    REQUIRE(a.box.min == b.box.min);
    REQUIRE(a.box.max == b.box.max);
    REQUIRE(m.map().voxels_of(policy, i) == back.map.voxels_of(policy, i));
    REQUIRE(m.map().hits_of(policy, i) == back.map.hits_of(policy, i));
  }
  REQUIRE(disc::to_host(policy, m.map().clip().features())
          == disc::to_host(policy, back.map.clip().features()));
  REQUIRE(disc::to_host(policy, m.map().dino().weight())
          == disc::to_host(policy, back.map.dino().weight()));
  REQUIRE(disc::to_host(policy, m.map().clip().counts())
          == disc::to_host(policy, back.map.clip().counts()));
  // A loaded map keeps integrating.
  disc::mapper<TestType> again(policy, small_config(), channels, channels);
  again.reset(disc::load_map(policy, file).map, back.frames);
  REQUIRE(again.map().alive_count() == 3);

  std::ifstream in(file, std::ios::binary);
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), {});
  auto write = [&](const std::vector<char>& b) {
    const auto bad = temp_file("bad.discmap");
    std::ofstream(bad, std::ios::binary).write(b.data(), static_cast<std::streamsize>(b.size()));
    return bad;
  };
  auto rejected = [&](std::vector<char> b, const std::string& why) {
    const auto bad = write(b);
    disc_test::require_disc_error([&] { (void)disc::load_map(policy, bad); }, why);
  };
  rejected({bytes.begin(), bytes.begin() + 100}, "checksum mismatch");
  rejected({bytes.begin(), bytes.begin() + 5}, "bad magic");
  auto flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x10;
  rejected(flipped, "checksum mismatch");
  auto magic = bytes;
  magic[0] = 'X';
  rejected(magic, "bad magic");
  auto version = bytes;
  version[8] = 4;
  rejected(version, "format version 4 is not supported (this disc reads versions 1 to 3)");
  disc_test::require_disc_error(
      [&] { (void)disc::load_map(policy, temp_file("does_not_exist.discmap")); }, "cannot open");
  // A save that cannot write leaves the old file as it was.
  disc_test::require_disc_error(
      [&] { disc::save_map(policy, m.map(), 0, std::filesystem::path("/nonexistent/dir/x.map")); },
      "cannot be opened for writing");
  std::filesystem::remove(file);
}

TEMPLATE_TEST_CASE("PLY export writes every voxel of every instance", "[map]", DISC_TEST_POLICIES) {
  const auto policy = disc_test::make_policy<TestType>();
  const feature_model dino(25, 3), clip(26, 3);
  const auto m = mapped(policy, dino, clip);
  const auto file = temp_file("map.ply");
  disc::export_map_ply(policy, m.map(), file);
  const auto cloud = disc::io::read_ply(file);
  REQUIRE(cloud.points.size() == m.map().voxel_count());
  const auto* inst = cloud.property("instance");
  REQUIRE(inst != nullptr);
  std::vector<float> scores(m.map().size(), 0.5f);
  disc::export_map_ply(policy, m.map(), file, disc::map_colouring::score, scores);
  disc_test::require_disc_error(
      [&] {
        disc::export_map_ply(policy, m.map(), file, disc::map_colouring::label,
                             std::span<const float>(scores).first(1));
      },
      "values has 1 entries");
  std::filesystem::remove(file);
}

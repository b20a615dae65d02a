// disc::adjacency against brute force over the instances' voxel lists, on a mapped scene with
// two touching boxes (a box on a table top) and a box far from both.
#include "scene_support.hpp"

#include <disc/map/adjacency.hpp>
#include <disc/map/query.hpp>

#include <cstdlib>
#include <map>
#include <tuple>

namespace map_adjacency_test {

/// (first, second) -> (shared, contacts) by brute force.
template <class P, class Map>
std::map<std::pair<std::uint32_t, std::uint32_t>, std::pair<std::uint32_t, std::uint32_t>>
brute_force(const P& policy, const Map& map) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::pair<std::uint32_t, std::uint32_t>> out;
  std::vector<std::vector<disc::voxel_key>> sets(map.size());
  for (std::uint32_t i = 0; i < map.size(); ++i)
    sets[i] = map.voxels_of(policy, i);
  for (std::uint32_t a = 0; a < map.size(); ++a)
    for (std::uint32_t b = a + 1; b < map.size(); ++b) {
      std::uint32_t shared = 0, contacts = 0;
      for (const auto& v : sets[a])
        for (const auto& w : sets[b]) {
          shared += v == w;
          contacts += std::abs(v.x() - w.x()) <= 1 && std::abs(v.y() - w.y()) <= 1
                      && std::abs(v.z() - w.z()) <= 1;
        }
      if (contacts) out[{a, b}] = {shared, contacts};
    }
  return out;
}

}  // namespace map_adjacency_test

TEMPLATE_TEST_CASE("adjacency matches brute force", "[map]", DISC_TEST_POLICIES) {
  using namespace map_scene_test;
  const auto policy = disc_test::make_policy<TestType>();
  const std::vector<box_object> boxes{{{-0.5f, -0.3f, 0.0f}, {0.5f, 0.3f, 0.3f}, 1},
                                      {{-0.1f, -0.1f, 0.3f}, {0.1f, 0.1f, 0.5f}, 2},
                                      {{1.0f, -0.2f, 0.0f}, {1.3f, 0.2f, 0.3f}, 3}};
  const feature_model dino(31, 3), clip(32, 3);
  disc::mapper<TestType> m(policy, small_config(), channels, channels);
  for (int k = 0; k < 3; ++k) {
    const auto pose =
        look_at({0.3f + 0.4f * static_cast<float>(k), -2.0f, 1.2f}, {0.3f, 0.0f, 0.25f});
    const auto f = make_frame(
        policy, boxes, pose, dino, clip, 3, [](int id, int, int) { return id; },
        70 + static_cast<std::uint64_t>(k));
    m.integrate(f.input());
  }
  REQUIRE(m.map().alive_count() == 3);
  const auto want = map_adjacency_test::brute_force(policy, m.map());
  const auto adj = disc::adjacency(policy, m.map());
  const auto first = disc::to_host(policy, adj.first), second = disc::to_host(policy, adj.second);
  const auto shared = disc::to_host(policy, adj.shared),
             contacts = disc::to_host(policy, adj.contacts);
  REQUIRE(adj.size == want.size());
  REQUIRE(adj.size >= 1);  // the box touches the table
  std::size_t i = 0;
  for (const auto& [pair, counts] : want) {
    REQUIRE(first[i] == pair.first);
    REQUIRE(second[i] == pair.second);
    REQUIRE(shared[i] == counts.first);
    REQUIRE(contacts[i] == counts.second);
    ++i;
  }
  // The far box has no edge.
  const disc::voxel_index index(policy, m.map());
  const auto far = disc::to_host(
      policy,
      disc::instance_at(policy, index,
                        disc_test::on(policy, std::vector<disc::vec3f>{{1.15f, -0.2f, 0.15f},
                                                                       {1.15f, -0.21f, 0.15f}})));
  const std::uint32_t far_id = far[0] != disc::instance_record::none ? far[0] : far[1];
  REQUIRE(far_id != disc::instance_record::none);
  for (std::size_t e = 0; e < adj.size; ++e) {
    REQUIRE(first[e] != far_id);
    REQUIRE(second[e] != far_id);
  }
}

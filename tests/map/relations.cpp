// The mapper's relation layer (disc::relation_layer, read through mapper::relations) against a
// recount of the whole map (disc::adjacency, itself tested against brute force), frame after
// frame, through new instances, growth, a merge, finalize and reads that skip frames.
#include "scene_support.hpp"

#include <disc/map/adjacency.hpp>
#include <disc/map/relations.hpp>

#include <vector>

namespace map_relations_test {

template <class P, class E>
void require_equal(const P& policy, const E& got, const E& want) {
  REQUIRE(got.size == want.size);
  REQUIRE(disc::to_host(policy, got.first) == disc::to_host(policy, want.first));
  REQUIRE(disc::to_host(policy, got.second) == disc::to_host(policy, want.second));
  REQUIRE(disc::to_host(policy, got.shared) == disc::to_host(policy, want.shared));
  REQUIRE(disc::to_host(policy, got.contacts) == disc::to_host(policy, want.contacts));
}

}  // namespace map_relations_test

TEMPLATE_TEST_CASE("relations stay equal to a recount of the map", "[map][relations]",
                   DISC_TEST_POLICIES) {
  using namespace map_scene_test;
  const auto policy = disc_test::make_policy<TestType>();
  // A table top, a box on it, a box beside it and a far box.
  const std::vector<box_object> boxes{{{-0.5f, -0.3f, 0.0f}, {0.5f, 0.3f, 0.3f}, 1},
                                      {{-0.1f, -0.1f, 0.3f}, {0.1f, 0.1f, 0.5f}, 2},
                                      {{0.5f, -0.2f, 0.0f}, {0.8f, 0.2f, 0.25f}, 3},
                                      {{1.4f, -0.2f, 0.0f}, {1.7f, 0.2f, 0.3f}, 4}};
  const feature_model dino(51, 4), clip(52, 4);
  disc::mapper<TestType> m(policy, small_config(), channels, channels);
  std::size_t edges_seen = 0;
  for (int k = 0; k < 7; ++k) {
    const auto pose =
        look_at({0.2f * static_cast<float>(k) - 0.3f, -2.1f, 1.1f}, {0.4f, 0.0f, 0.25f});
    // Frames 0-2 see the table split in two masks, later frames whole: the halves merge.
    const bool split = k < 3;
    const auto f = make_frame(
        policy, boxes, pose, dino, clip, 5,
        [split](int id, int u, int) { return split && id == 1 && u < W / 2 ? 5 : id; },
        90 + static_cast<std::uint64_t>(k));
    const auto st = m.integrate(f.input());
    CAPTURE(k, describe(st));
    if (k == 4) continue;  // a frame whose changes wait for the next read
    const auto& got = m.relations();
    map_relations_test::require_equal(policy, got, disc::adjacency(policy, m.map()));
    edges_seen += got.size;
  }
  REQUIRE(edges_seen >= 6);  // the scene has touching instances in every frame
  m.finalize();
  map_relations_test::require_equal(policy, m.relations(), disc::adjacency(policy, m.map()));
  const auto& again = m.relations();  // nothing changed: the same edges, no recount needed
  map_relations_test::require_equal(policy, again, disc::adjacency(policy, m.map()));
}

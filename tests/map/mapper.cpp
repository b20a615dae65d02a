// disc::mapper on analytic box scenes whose truth is known: one object seen from many poses,
// an object split into two masks then seen whole, touching objects with different DINO
// directions, the best-quality CLIP view, segment-order independence, finalize and errors.
#include "scene_support.hpp"

#include <algorithm>
#include <set>

namespace map_mapper_test {
using namespace map_scene_test;

/// The alive instances' voxel sets, as a sorted set of sorted key lists.
template <class P, class Mapper>
std::set<std::vector<std::uint64_t>> voxel_sets(const P& policy, const Mapper& m) {
  std::set<std::vector<std::uint64_t>> out;
  const auto rec = disc::to_host(policy, m.map().records());
  for (std::uint32_t i = 0; i < rec.size(); ++i) {
    if (!rec[i].alive) continue;
    std::vector<std::uint64_t> keys;
    for (auto k : m.map().voxels_of(policy, i))
      keys.push_back(k.bits);
    REQUIRE(std::is_sorted(keys.begin(), keys.end()));
    out.insert(keys);
  }
  return out;
}

inline std::vector<Eigen::Matrix4f> orbit(Eigen::Vector3f centre, float radius, int n,
                                          float height) {
  std::vector<Eigen::Matrix4f> poses;
  for (int k = 0; k < n; ++k) {
    const float a = 0.6f * static_cast<float>(k) / static_cast<float>(n) - 0.3f;
    poses.push_back(look_at(
        centre + Eigen::Vector3f(radius * std::cos(a), radius * std::sin(a), height), centre));
  }
  return poses;
}

}  // namespace map_mapper_test

using namespace map_mapper_test;

TEMPLATE_TEST_CASE("one object seen from many poses stays one instance", "[map]",
                   DISC_TEST_POLICIES) {
  const auto policy = disc_test::make_policy<TestType>();
  const std::vector<box_object> boxes{{{-0.3f, -0.2f, 0.0f}, {0.3f, 0.2f, 0.4f}, 1}};
  const feature_model dino(1, 1), clip(2, 1);
  disc::mapper<TestType> m(policy, small_config(), channels, channels);
  int frame = 0;
  for (const auto& pose : orbit({0, 0, 0.2f}, 1.5f, 8, 0.6f)) {
    const auto f = make_frame(
        policy, boxes, pose, dino, clip, 1, [](int, int, int) { return 1; }, 100 + frame++);
    const auto st = m.integrate(f.input());
    REQUIRE(st.segments_used == 1);
    REQUIRE(st.instances == 1);
    if (frame > 1) REQUIRE(st.associated == 1);
  }
  const auto rec = m.map().record(policy, 0);
  REQUIRE(rec.observations == 8);
  REQUIRE(rec.first_frame == 0);
  REQUIRE(rec.last_frame == 7);
  REQUIRE(m.map().alive_count() == 1);
}

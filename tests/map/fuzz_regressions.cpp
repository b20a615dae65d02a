// Regression tests of what the fuzz targets (tests/fuzz, docs/reliability.md) found in the map
// files and the mapper: each input, reduced by hand, and the behaviour it must have.
#include "scene_support.hpp"

#include <disc/map/serialize.hpp>

#include <filesystem>

namespace map_fuzz_regressions_test {
using namespace map_scene_test;
}  // namespace map_fuzz_regressions_test

TEMPLATE_TEST_CASE("fuzz: maps without ids or without voxels save and load", "[map][fuzz]",
                   DISC_TEST_POLICIES) {
  using namespace map_fuzz_regressions_test;
  // disc_fuzz_map_file, crash-7fe89b46 (the empty-map seed): load_map's byte_reader::get<T>(0)
  // memcpy'd into the null data() of an empty std::vector, which UBSan reports (nonnull-attribute)
  // though no byte moves. serialize.hpp now skips empty copies; under scripts/sanitize.sh this
  // test is the regression check.
  const auto policy = disc_test::make_policy<TestType>();
  using M = disc::memory_space_t<TestType>;
  const disc_test::temp_dir dir("disc_fuzz_regression_");
  const auto file = dir.path / "empty.discmap";
  const disc::instance_map<M> empty(policy, 0.05f, 4, 3);
  disc::save_map(policy, empty, 7, file);
  const auto back = disc::load_map(policy, file);
  REQUIRE(back.frames == 7);
  REQUIRE(back.map.size() == 0);
  REQUIRE(back.map.dino().channels() == 4);
  // Instances that finalize dropped keep their records but no voxels: ids without voxels.
  auto cfg = small_config();
  cfg.min_voxels = 1u << 30;
  disc::mapper<TestType> m(policy, cfg, channels, channels);
  const feature_model dino(41, 1), clip(42, 1);
  const std::vector<box_object> boxes{{{-0.3f, -0.3f, 0.0f}, {0.3f, 0.3f, 0.4f}, 1}};
  const auto f = make_frame(
      policy, boxes, look_at({1.5f, 0, 0.6f}, {0, 0, 0.2f}), dino, clip, 1,
      [](int, int, int) { return 1; }, 5);
  m.integrate(f.input());
  REQUIRE(m.finalize().instances == 0);
  disc::save_map(policy, m.map(), m.frames(), file);
  const auto dropped = disc::load_map(policy, file);
  REQUIRE(dropped.map.size() == m.map().size());
  REQUIRE(dropped.map.alive_count() == 0);
  REQUIRE(dropped.map.voxel_count() == 0);
}

TEST_CASE("fuzz: a mapper config with a bad front-end setting fails at construction",
          "[map][fuzz]") {
  using namespace map_fuzz_regressions_test;
  // Found while fuzzing integrate: validate(mapper_config) did not check the front end's DBSCAN
  // and filter settings, so a NaN dbscan_eps built a mapper that then rejected every frame.
  const disc::host policy;
  const auto rejects = [&](auto spoil, const char* name) {
    disc::mapper_config c = small_config();
    spoil(c);
    INFO(name);
    try {
      disc::mapper<disc::host> m(policy, c, channels, channels);
      FAIL("accepted");
    } catch (const disc::error& e) {
      REQUIRE(std::string(e.what()).find(name) != std::string::npos);
    }
  };
  rejects([](disc::mapper_config& c) { c.frontend.dbscan_eps = NAN; }, "dbscan_eps");
  rejects([](disc::mapper_config& c) { c.frontend.dbscan_eps = 0.0f; }, "dbscan_eps");
  rejects([](disc::mapper_config& c) { c.frontend.dbscan_min_points = 0; }, "dbscan_min_points");
  rejects([](disc::mapper_config& c) { c.frontend.min_keep_fraction = 1.5; }, "min_keep_fraction");
  rejects([](disc::mapper_config& c) { c.frontend.filter.min_confidence = NAN; }, "min_confidence");
  rejects([](disc::mapper_config& c) { c.frontend.filter.max_bbox_ratio = NAN; }, "max_bbox_ratio");
}

// Regression tests of what the fuzz targets (tests/fuzz, docs/reliability.md) found in the map
// files and the mapper: each input, reduced by hand, and the behaviour it must have.
#include "scene_support.hpp"

#include <disc/map/serialize.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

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

TEMPLATE_TEST_CASE("fuzz: a map file whose records disagree with their voxels is rejected",
                   "[map][fuzz]", DISC_TEST_POLICIES) {
  using namespace map_fuzz_regressions_test;
  // disc_fuzz_map_file (CI, stop 34): a record whose box lay 2^32 voxels from its voxels loaded,
  // and finalize's region search converted that coordinate to int (UBSan: float-cast-overflow).
  // load_map now checks every alive record's box against its voxels' cubes and that its voxels
  // ascend, which the overlap's binary searches need.
  const auto policy = disc_test::make_policy<TestType>();
  const disc_test::temp_dir dir("disc_fuzz_regression_");
  disc::mapper<TestType> m(policy, small_config(), channels, channels);
  const feature_model dino(43, 2), clip(44, 2);
  const std::vector<box_object> boxes{{{-0.3f, -0.3f, 0.0f}, {0.0f, 0.3f, 0.4f}, 1},
                                      {{0.1f, -0.3f, 0.0f}, {0.4f, 0.3f, 0.3f}, 2}};
  const auto f = make_frame(
      policy, boxes, look_at({1.5f, 0, 0.6f}, {0, 0, 0.2f}), dino, clip, 2,
      [](int id, int, int) { return id; }, 5);
  m.integrate(f.input());
  const auto file = dir.path / "good.discmap";
  disc::save_map(policy, m.map(), m.frames(), file);
  std::ifstream in(file, std::ios::binary);
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), {});
  const auto rec = disc::to_host(policy, m.map().records());
  REQUIRE(rec.size() == 2);
  REQUIRE((rec[0].alive == 1 && rec[0].voxel_count >= 2));
  // The file's offsets (docs/api/map.md): a 52-byte header, then 52-byte records (box at 8), then
  // the keys; the hash over every byte before it is recomputed so the content checks run.
  constexpr std::size_t header = 52, record = 52, box_at = 8;
  const std::size_t keys_at = header + rec.size() * record;
  const auto load = [&](std::vector<char> b) {
    b.resize(b.size() - 8);
    const std::uint64_t h = disc::detail::fnv1a(b, b.size());
    const char* hp = reinterpret_cast<const char*>(&h);
    b.insert(b.end(), hp, hp + 8);
    const auto bad = dir.path / "bad.discmap";
    std::ofstream(bad, std::ios::binary).write(b.data(), static_cast<std::streamsize>(b.size()));
    return disc::load_map(policy, bad);
  };
  REQUIRE(load(bytes).map.alive_count() == 2);  // the rewrite alone changes nothing
  const auto with_box_float = [&](std::size_t face, float value) {
    auto b = bytes;
    std::memcpy(b.data() + header + box_at + face * 4, &value, 4);
    return b;
  };
  const float s = m.map().voxel_size();
  const std::string not_union = "record 0: its box is not the union of its voxels' cubes";
  disc_test::require_disc_error([&] { (void)load(with_box_float(0, -4.294967296e9f * s)); },
                                not_union);
  disc_test::require_disc_error([&] { (void)load(with_box_float(4, NAN)); }, not_union);
  disc_test::require_disc_error([&] { (void)load(with_box_float(5, INFINITY)); }, not_union);
  disc_test::require_disc_error([&] { (void)load(with_box_float(3, rec[0].box.max.x + s)); },
                                not_union);
  // Within a quarter voxel is rounding, not a different box: it loads.
  REQUIRE(load(with_box_float(2, rec[0].box.min.z + 0.2f * s)).map.alive_count() == 2);
  // Voxels out of order, duplicated, or not keys.
  const auto with_key = [&](std::size_t k, std::uint64_t value) {
    auto b = bytes;
    std::memcpy(b.data() + keys_at + (rec[0].voxel_begin + k) * 8, &value, 8);
    return b;
  };
  const auto key = [&](std::size_t k) {
    return m.map().voxels_of(policy, 0)[k].bits;
  };
  const std::string order = "record 0: voxel 1 is not a key above the previous one";
  disc_test::require_disc_error([&] { (void)load(with_key(1, key(0))); }, order);
  disc_test::require_disc_error([&] { (void)load(with_key(1, key(0) - 1)); }, order);
  disc_test::require_disc_error([&] { (void)load(with_key(1, ~std::uint64_t{0})); }, order);
  // Two alive records over the same voxels (a file could make the checks quadratic).
  auto shared = bytes;
  std::memcpy(shared.data() + header + record, &rec[0].voxel_begin, 4);
  disc_test::require_disc_error([&] { (void)load(shared); }, "records 0 and 1 share voxels");
  // An alive record without voxels has no box.
  auto hollow = bytes;
  const std::uint32_t zero = 0;
  std::memcpy(hollow.data() + header + record + 4, &zero, 4);
  disc_test::require_disc_error([&] { (void)load(hollow); }, "record 1 has a box but no voxels");
}

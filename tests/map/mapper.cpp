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

/// A box on a table top: they touch along a face and share boundary voxels.
inline std::vector<box_object> box_on_table() {
  return {{{-0.5f, -0.3f, 0.0f}, {0.5f, 0.3f, 0.3f}, 1},
          {{-0.1f, -0.1f, 0.3f}, {0.1f, 0.1f, 0.5f}, 2}};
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

TEMPLATE_TEST_CASE("an object split into two masks, then seen whole, merges", "[map]",
                   DISC_TEST_POLICIES) {
  const auto policy = disc_test::make_policy<TestType>();
  const std::vector<box_object> boxes{{{-0.4f, -0.2f, 0.0f}, {0.4f, 0.2f, 0.4f}, 1}};
  const feature_model dino(3, 1), clip(4, 1);
  disc::mapper<TestType> m(policy, small_config(), channels, channels);
  const auto poses = orbit({0, 0, 0.2f}, 1.5f, 3, 0.6f);
  // Frame 0: the left and right halves of the image are two masks.
  auto split = make_frame(
      policy, boxes, poses[0], dino, clip, 2, [](int, int u, int) { return u < W / 2 ? 1 : 2; }, 7);
  auto st = m.integrate(split.input());
  const std::string first = describe(st);
  CAPTURE(first);
  REQUIRE(st.segments_used == 2);
  REQUIRE(st.new_instances + st.associated <= 2);
  const std::size_t after_split = st.instances;
  // Frame 1: one mask covers both halves: the halves' instances join through it.
  auto whole = make_frame(
      policy, boxes, poses[1], dino, clip, 1, [](int, int, int) { return 1; }, 8);
  st = m.integrate(whole.input());
  const std::string second = describe(st);
  CAPTURE(second);
  REQUIRE(st.instances == 1);
  REQUIRE(st.merged == after_split - 1);
  // Every id ever given resolves to the survivor.
  std::set<std::uint32_t> survivors;
  for (std::uint32_t id = 0; id < m.map().size(); ++id)
    survivors.insert(m.map().resolve(policy, id));
  REQUIRE(survivors.size() == 1);
  REQUIRE(m.map().record(policy, *survivors.begin()).observations == 3);
}

TEMPLATE_TEST_CASE("touching objects with dissimilar DINO features never merge", "[map]",
                   DISC_TEST_POLICIES) {
  const auto policy = disc_test::make_policy<TestType>();
  const auto boxes = box_on_table();
  const feature_model dino(5, 2), clip(6, 2);
  auto cfg = small_config();
  cfg.merge_overlap = 0.0f;  // only the DINO gate can keep them apart
  cfg.assoc_overlap = 0.0f;
  disc::mapper<TestType> m(policy, cfg, channels, channels);
  int k = 0;
  for (const auto& pose : orbit({0, 0, 0.3f}, 1.6f, 6, 0.9f)) {
    const auto f = make_frame(
        policy, boxes, pose, dino, clip, 2, [](int id, int, int) { return id; }, 20 + k++);
    const auto st = m.integrate(f.input());
    REQUIRE(st.instances == 2);
  }
  REQUIRE(m.map().alive_count() == 2);
  REQUIRE(m.finalize().instances == 2);
}

TEMPLATE_TEST_CASE("one mask over two dissimilar instances does not weld them", "[map]",
                   DISC_TEST_POLICIES) {
  const auto policy = disc_test::make_policy<TestType>();
  // The box on the table again, first with a mask each (each segment shares boundary voxels with
  // the other object's instance), then with one mask over both (a segmenter's merge). With the
  // association gate open, every segment passes it with both instances; the instances fail the
  // merge gate against each other, so a segment joins its best instance only and never welds
  // the two together through union-find.
  const auto boxes = box_on_table();
  const feature_model dino(5, 2), clip(6, 2);
  float ab = 0;
  for (std::uint32_t c = 0; c < channels; ++c)
    ab += dino.direction[1][c] * dino.direction[2][c];
  REQUIRE(ab < 0.3f);
  auto cfg = small_config();
  cfg.assoc_overlap = 0.0f;  // any shared voxel and any DINO cosine associate
  cfg.assoc_dino = -1.0f;
  disc::mapper<TestType> m(policy, cfg, channels, channels);
  const auto poses = orbit({0, 0, 0.3f}, 1.6f, 6, 0.9f);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const bool merged_mask = i >= 3;
    const auto f = make_frame(
        policy, boxes, poses[i], dino, clip, merged_mask ? 1 : 2,
        [=](int id, int, int) { return merged_mask ? 1 : id; }, 60 + i);
    const auto st = m.integrate(f.input());
    INFO("frame " << i << ": " << describe(st));
    REQUIRE(st.instances == 2);
    if (merged_mask) REQUIRE(st.associated == 1);
  }
  REQUIRE(m.finalize().instances == 2);
}

TEMPLATE_TEST_CASE("a low-quality view never replaces a better CLIP feature", "[map]",
                   DISC_TEST_POLICIES) {
  const auto policy = disc_test::make_policy<TestType>();
  const std::vector<box_object> boxes{{{-0.3f, -0.3f, 0.0f}, {0.3f, 0.3f, 0.6f}, 1}};
  const feature_model dino(7, 1), clip(8, 1);
  disc::mapper<TestType> m(policy, small_config(), channels, channels);
  // Near (large in the image, high S_size) first, then far views (small, lower quality).
  std::vector<float> qualities;
  std::vector<float> best_feature;
  int k = 0;
  for (float r : {1.2f, 2.5f, 3.5f, 1.0f, 4.0f}) {
    const auto pose = look_at({r, 0.2f, 0.8f}, {0, 0, 0.3f});
    const auto f = make_frame(
        policy, boxes, pose, dino, clip, 1, [](int, int, int) { return 1; }, 40 + k++);
    m.integrate(f.input());
    const auto q = disc::to_host(policy, m.map().clip().quality())[0];
    qualities.push_back(q);
    REQUIRE(q > 0.0f);
  }
  // The stored quality is the running maximum and only rises.
  for (std::size_t i = 1; i < qualities.size(); ++i)
    REQUIRE(qualities[i] >= qualities[i - 1]);
  REQUIRE(qualities[2] == qualities[1]);  // farther views did not replace
  REQUIRE(qualities[3] > qualities[2]);   // the closest view did
  REQUIRE(qualities[4] == qualities[3]);
}

TEMPLATE_TEST_CASE("chains of merges give the same map in any segment order", "[map]",
                   DISC_TEST_POLICIES) {
  const auto policy = disc_test::make_policy<TestType>();
  // Three boxes in a row; frame 0 sees each as 3 vertical strips (9 masks); frame 1 sees each
  // whole. Mask numbering is permuted between runs.
  const std::vector<box_object> boxes{{{-0.9f, -0.2f, 0.0f}, {-0.35f, 0.2f, 0.4f}, 1},
                                      {{-0.3f, -0.2f, 0.0f}, {0.3f, 0.2f, 0.4f}, 2},
                                      {{0.35f, -0.2f, 0.0f}, {0.9f, 0.2f, 0.4f}, 3}};
  const feature_model dino(9, 3), clip(10, 3);
  std::set<std::vector<std::uint64_t>> reference;
  std::mt19937 rng(3);
  for (int run = 0; run < 4; ++run) {
    std::vector<int> perm(9);
    for (int i = 0; i < 9; ++i)
      perm[static_cast<std::size_t>(i)] = i + 1;
    if (run > 0) std::shuffle(perm.begin(), perm.end(), rng);
    disc::mapper<TestType> m(policy, small_config(), channels, channels);
    const auto pose = look_at({0.2f, -1.8f, 0.9f}, {0, 0, 0.2f});
    // Strips are thirds of each box's column range in the image.
    const auto r = render(boxes, pose);
    std::vector<int> umin(4, W), umax(4, -1);
    for (std::size_t i = 0; i < r.object.size(); ++i) {
      const int id = r.object[i], u = static_cast<int>(i % W);
      umin[static_cast<std::size_t>(id)] = std::min(umin[static_cast<std::size_t>(id)], u);
      umax[static_cast<std::size_t>(id)] = std::max(umax[static_cast<std::size_t>(id)], u);
    }
    auto strips = make_frame(
        policy, boxes, pose, dino, clip, 9,
        [&](int id, int u, int) {
          const auto k = static_cast<std::size_t>(id);
          const int strip = (u - umin[k]) * 3 / (umax[k] - umin[k] + 1);
          return perm[static_cast<std::size_t>((id - 1) * 3 + strip)];
        },
        11);
    const auto s0 = m.integrate(strips.input());
    REQUIRE(s0.segments_used == 9);
    auto whole = make_frame(
        policy, boxes, pose, dino, clip, 3, [&](int id, int, int) { return (id + run) % 3 + 1; },
        12);
    const auto s1 = m.integrate(whole.input());
    REQUIRE(s1.associated == 3);
    REQUIRE(s1.merged == 6);
    const auto sets = voxel_sets(policy, m);

    if (run == 0) {
      reference = sets;
      REQUIRE(m.map().alive_count() == 3);
    } else {
      REQUIRE(sets == reference);
    }
  }
}

TEMPLATE_TEST_CASE("finalize drops small and rarely seen instances", "[map]", DISC_TEST_POLICIES) {
  const auto policy = disc_test::make_policy<TestType>();
  const std::vector<box_object> big{{{-0.3f, -0.3f, 0.0f}, {0.3f, 0.3f, 0.4f}, 1}},
      both{{{-0.3f, -0.3f, 0.0f}, {0.3f, 0.3f, 0.4f}, 1},
           {{0.6f, -0.05f, 0.0f}, {0.7f, 0.05f, 0.1f}, 2}};
  const feature_model dino(11, 2), clip(12, 2);
  auto cfg = small_config();
  cfg.min_observations = 2;
  cfg.min_voxels = 1;
  disc::mapper<TestType> m(policy, cfg, channels, channels);
  const auto poses = orbit({0.2f, 0, 0.2f}, 1.8f, 3, 0.6f);
  auto f0 = make_frame(
      policy, both, poses[0], dino, clip, 2, [](int id, int, int) { return id; }, 1);
  m.integrate(f0.input());
  REQUIRE(m.map().alive_count() == 2);
  for (int k = 1; k < 3; ++k) {
    auto f = make_frame(
        policy, big, poses[static_cast<std::size_t>(k)], dino, clip, 1,
        [](int, int, int) { return 1; }, 1 + static_cast<std::uint64_t>(k));
    m.integrate(f.input());
  }
  const auto st = m.finalize();
  REQUIRE(st.dropped == 1);  // the small box, seen once
  REQUIRE(st.instances == 1);
  REQUIRE(m.map().resolve(policy, 1) == disc::instance_map<disc::memory_space_t<TestType>>::none);
  // Integration continues after finalize.
  auto f3 = make_frame(
      policy, big, poses[0], dino, clip, 1, [](int, int, int) { return 1; }, 9);
  REQUIRE(m.integrate(f3.input()).instances == 1);
}

TEMPLATE_TEST_CASE("integrate rejects frames that disagree with the map", "[map]",
                   DISC_TEST_POLICIES) {
  const auto policy = disc_test::make_policy<TestType>();
  const std::vector<box_object> boxes{{{-0.3f, -0.3f, 0.0f}, {0.3f, 0.3f, 0.4f}, 1}};
  const feature_model dino(13, 1), clip(14, 1);
  disc::mapper<TestType> m(policy, small_config(), channels, channels);
  const auto pose = look_at({1.5f, 0, 0.6f}, {0, 0, 0.2f});
  auto f = make_frame(
      policy, boxes, pose, dino, clip, 1, [](int, int, int) { return 1; }, 1);
  m.integrate(f.input());
  const auto before = voxel_sets(policy, m);
  auto in = f.input();
  in.dino.channels = channels - 1;
  disc_test::require_disc_error([&] { m.integrate(in); }, "the DINO grid has 15 channels");
  in = f.input();
  in.clip.image_cols = W / 2;
  disc_test::require_disc_error([&] { m.integrate(in); }, "the CLIP grid covers");
  in = f.input();
  in.clip.global_embedding = {};
  disc_test::require_disc_error([&] { m.integrate(in); }, "global");
  in = f.input();
  in.camera_to_world(0, 3) = std::numeric_limits<float>::quiet_NaN();
  disc_test::require_disc_error([&] { m.integrate(in); }, "disc::run_frontend");
  REQUIRE(voxel_sets(policy, m) == before);
  REQUIRE(m.frames() == 1);
  disc::mapper_config bad = small_config();
  bad.assoc_overlap = 1.5f;
  disc_test::require_disc_error([&] { disc::mapper<TestType>(policy, bad, channels, channels); },
                                "assoc_overlap must lie in [0, 1]");
}

#if DISC_HAS_CUDA
TEST_CASE("host and cuda mappers build the same instances", "[map][cuda]") {
  using namespace map_scene_test;
  const std::vector<box_object> boxes{{{-0.9f, -0.2f, 0.0f}, {-0.35f, 0.2f, 0.4f}, 1},
                                      {{-0.3f, -0.2f, 0.0f}, {0.3f, 0.2f, 0.4f}, 2},
                                      {{0.35f, -0.2f, 0.0f}, {0.9f, 0.2f, 0.4f}, 3}};
  const feature_model dino(41, 3), clip(42, 3);
  std::string log;
  auto run = [&](const auto& policy) {
    using P = std::decay_t<decltype(policy)>;
    disc::mapper<P> m(policy, small_config(), channels, channels);
    log += disc::is_cuda_policy_v<P> ? "\ncuda:" : "\nhost:";
    for (int k = 0; k < 4; ++k) {
      const auto pose = look_at({0.5f * static_cast<float>(k) - 0.7f, -2.0f, 0.9f}, {0, 0, 0.2f});
      const auto f = make_frame(
          policy, boxes, pose, dino, clip, 3,
          [](int id, int u, int) { return u < W / 2 ? id : (id % 3) + 1; },
          80 + static_cast<std::uint64_t>(k));
      log += "\n  " + describe(m.integrate(f.input()));
    }
    m.finalize();
    return voxel_sets(policy, m);
  };
  const auto on_host = run(disc::host{});
  const auto on_cuda = run(disc::cuda{});
  CAPTURE(log);
  REQUIRE(on_host.size() == on_cuda.size());
  REQUIRE(on_host == on_cuda);
}
#endif

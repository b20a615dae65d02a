// disc::sim::simulated_models: the segmenter's imperfections one at a time against the ground
// truth (exact relabelling, partitions, merges into touching neighbours, misses, minimum area,
// boundary-only morphology), the CLIP-like and DINO-like grids' structure, parity and errors.
#include "../support/test_support.hpp"

#include <disc/features/patch_grid.hpp>
#include <disc/sim.hpp>

#include <cmath>
#include <map>
#include <set>
#include <vector>

namespace sim_models_test {

constexpr int W = 160, H = 120;
inline disc::pinhole_camera camera() {
  return {130.0f, 130.0f, 79.5f, 59.5f, W, H};
}

struct world {
  disc::sim::scene scene;
  disc::sim::trajectory path;
};
inline const world& small_world() {
  static const world w = [] {
    world x;
    x.scene = disc::sim::generate_scene({1, 3, 25, 6});
    x.path = disc::sim::make_trajectory(x.scene);
    return x;
  }();
  return w;
}

/// Ground-truth instance images of a few frames of the trajectory.
inline std::vector<std::vector<std::uint32_t>> truth_frames() {
  const auto& w = small_world();
  const auto rs = disc::sim::make_render_scene(disc::host{1}, w.scene);
  std::vector<std::vector<std::uint32_t>> out;
  for (std::size_t k = 0; k < w.path.poses.size(); k += w.path.poses.size() / 8) {
    auto f = disc::sim::render(disc::host{1}, rs, camera(), w.path.poses[k]);
    out.push_back(disc::to_host(disc::host{1}, f.instance));
  }
  return out;
}

inline disc::sim::model_config perfect() {
  disc::sim::model_config c;
  c.seed = 5;
  auto& g = c.segmenter;
  g.split_probability = g.merge_probability = g.miss_probability = g.morph_probability = 0;
  g.min_area = 1;
  return c;
}

struct result {
  std::vector<std::int32_t> labels;
  std::vector<float> confidence;
  std::vector<std::uint32_t> source;
  std::uint32_t count;
};

template <class P>
result segment(const P& policy, const disc::sim::model_config& c,
               const std::vector<std::uint32_t>& truth, std::uint64_t frame) {
  const auto m = disc::sim::make_simulated_models(policy, small_world().scene, c);
  auto img = disc_test::on(policy, truth);
  auto r = m.segment(policy, img.view(), W, H, frame);
  return {disc::to_host(policy, r.labels), disc::to_host(policy, r.confidence),
          disc::to_host(policy, r.source_instance), r.count};
}

inline std::map<std::uint32_t, std::size_t> areas(const std::vector<std::uint32_t>& truth) {
  std::map<std::uint32_t, std::size_t> a;
  for (auto id : truth)
    if (id != 0) ++a[id];
  return a;
}

inline bool touching(const std::vector<std::uint32_t>& t, std::uint32_t a, std::uint32_t b) {
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const auto id = t[static_cast<std::size_t>(v * W + u)];
      if (id != a) continue;
      if ((u + 1 < W && t[static_cast<std::size_t>(v * W + u + 1)] == b)
          || (u > 0 && t[static_cast<std::size_t>(v * W + u - 1)] == b)
          || (v + 1 < H && t[static_cast<std::size_t>((v + 1) * W + u)] == b)
          || (v > 0 && t[static_cast<std::size_t>((v - 1) * W + u)] == b))
        return true;
    }
  return false;
}

inline float cosine(const float* a, const float* b, std::size_t n) {
  double d = 0, na = 0, nb = 0;
  for (std::size_t k = 0; k < n; ++k)
    d += double(a[k]) * b[k], na += double(a[k]) * a[k], nb += double(b[k]) * b[k];
  return static_cast<float>(d / std::sqrt(na * nb));
}

}  // namespace sim_models_test

TEMPLATE_TEST_CASE("sim models: a perfect segmenter relabels the truth exactly", "[sim][models]",
                   DISC_TEST_POLICIES) {
  using namespace sim_models_test;
  const auto policy = disc_test::make_policy<TestType>();
  for (const auto& truth : truth_frames()) {
    const auto r = segment(policy, perfect(), truth, 3);
    const auto a = areas(truth);
    REQUIRE(r.count == a.size());
    std::uint32_t k = 0;
    for (const auto& [id, area] : a)
      REQUIRE(r.source[k++] == id);  // masks in instance order
    for (std::size_t i = 0; i < truth.size(); ++i) {
      const std::int32_t l = r.labels[i];
      REQUIRE((l == 0) == (truth[i] == 0));
      if (l > 0) REQUIRE(r.source[static_cast<std::size_t>(l - 1)] == truth[i]);
    }
    for (float c : r.confidence)
      REQUIRE((c >= 0.05f && c <= 1.0f));
  }
}

TEMPLATE_TEST_CASE("sim models: split, merge, miss and minimum area", "[sim][models]",
                   DISC_TEST_POLICIES) {
  using namespace sim_models_test;
  const auto policy = disc_test::make_policy<TestType>();
  const auto frames = truth_frames();
  SECTION("large instances split into 2 or 3 parts that partition them") {
    auto c = perfect();
    c.segmenter.split_probability = 1;
    c.segmenter.split_area = 0.02f;
    std::size_t split = 0;
    for (const auto& truth : frames) {
      const auto r = segment(policy, c, truth, 1);
      std::map<std::uint32_t, std::set<std::int32_t>> parts;
      for (std::size_t i = 0; i < truth.size(); ++i) {
        REQUIRE((r.labels[i] == 0) == (truth[i] == 0));
        if (truth[i]) {
          REQUIRE(r.source[static_cast<std::size_t>(r.labels[i] - 1)] == truth[i]);
          parts[truth[i]].insert(r.labels[i]);
        }
      }
      for (const auto& [id, area] : areas(truth)) {
        const bool large = area >= static_cast<std::size_t>(std::ceil(0.02f * W * H));
        if (!large) REQUIRE(parts[id].size() == 1);
        if (large) REQUIRE((parts[id].size() >= 2 && parts[id].size() <= 3));
        split += large;
      }
    }
    CHECK(split > 0);
  }
  SECTION("small instances merge into a touching large one") {
    auto c = perfect();
    c.segmenter.merge_probability = 1;
    c.segmenter.merge_area = 0.01f;
    const std::size_t small_px = static_cast<std::size_t>(std::ceil(0.01f * W * H));
    std::size_t merged = 0;
    for (const auto& truth : frames) {
      const auto r = segment(policy, c, truth, 2);
      const auto a = areas(truth);
      for (std::size_t i = 0; i < truth.size(); ++i) {
        if (!truth[i]) continue;
        const std::uint32_t src = r.source[static_cast<std::size_t>(r.labels[i] - 1)];
        if (src != truth[i]) {
          REQUIRE(a.at(truth[i]) < small_px);
          REQUIRE(a.at(src) >= small_px);
          ++merged;
        }
      }
      // Each merge target touches the merged instance in the image.
      std::set<std::pair<std::uint32_t, std::uint32_t>> pairs;
      for (std::size_t i = 0; i < truth.size(); ++i)
        if (truth[i] && r.source[static_cast<std::size_t>(r.labels[i] - 1)] != truth[i])
          pairs.insert({truth[i], r.source[static_cast<std::size_t>(r.labels[i] - 1)]});
      for (const auto& [x, y] : pairs)
        REQUIRE(touching(truth, x, y));
    }
    CHECK(merged > 0);
  }
  SECTION("misses and the minimum area") {
    auto c = perfect();
    c.segmenter.miss_probability = 1;
    auto r = segment(policy, c, frames[0], 0);
    REQUIRE(r.count == 0);
    for (auto l : r.labels)
      REQUIRE(l == 0);
    c = perfect();
    c.segmenter.min_area = 200;
    for (const auto& truth : frames) {
      r = segment(policy, c, truth, 0);
      std::size_t expect = 0;
      for (const auto& [id, area] : areas(truth))
        expect += area >= 200;
      REQUIRE(r.count == expect);
      const auto a = areas(truth);
      for (std::size_t i = 0; i < truth.size(); ++i)
        if (r.labels[i]) REQUIRE(a.at(truth[i]) >= 200);
    }
    c = perfect();
    c.segmenter.segment_structure = false;
    r = segment(policy, c, frames[0], 0);
    for (auto s : r.source)
      REQUIRE_FALSE(disc::sim::is_structural(small_world().scene.class_of(s)));
  }
}

TEMPLATE_TEST_CASE("sim models: morphology changes only boundaries; defaults are deterministic",
                   "[sim][models]", DISC_TEST_POLICIES) {
  using namespace sim_models_test;
  const auto policy = disc_test::make_policy<TestType>();
  for (const auto& truth : truth_frames()) {
    disc::sim::model_config c;
    c.seed = 9;
    c.segmenter.morph_probability = 0;
    const auto plain = segment(policy, c, truth, 4);
    c.segmenter.morph_probability = 1;
    c.segmenter.morph_radius = 2;
    const auto morphed = segment(policy, c, truth, 4);
    REQUIRE(morphed.count == plain.count);
    std::size_t changed = 0;
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        const std::size_t i = static_cast<std::size_t>(v * W + u);
        if (morphed.labels[i] == plain.labels[i]) continue;
        ++changed;
        bool near_boundary = false;
        for (int dv = -2; dv <= 2; ++dv)
          for (int du = -2; du <= 2; ++du) {
            const int uu = u + du, vv = v + dv;
            if (uu >= 0 && vv >= 0 && uu < W && vv < H
                && plain.labels[static_cast<std::size_t>(vv * W + uu)] != plain.labels[i])
              near_boundary = true;
          }
        REQUIRE(near_boundary);
      }
    CHECK(changed > 0);
    // The default model: same frame, same masks; on every backend the host's.
    disc::sim::model_config d;
    const auto a = segment(policy, d, truth, 12), b = segment(policy, d, truth, 12);
    const auto h = segment(disc::host{}, d, truth, 12);
    REQUIRE(a.labels == b.labels);
    REQUIRE(a.labels == h.labels);
    REQUIRE(a.confidence == h.confidence);
    REQUIRE(a.source == h.source);
  }
}

TEMPLATE_TEST_CASE("sim models: CLIP-like and DINO-like grids", "[sim][models]",
                   DISC_TEST_POLICIES) {
  using namespace sim_models_test;
  const auto policy = disc_test::make_policy<TestType>();
  const auto& w = small_world();
  const auto m = disc::sim::make_simulated_models(policy, w.scene);
  const auto hm = disc::sim::make_simulated_models(disc::host{}, w.scene);
  const auto frames = truth_frames();
  const auto text = m.text_embeddings();
  const std::uint32_t C = m.config().features.clip_channels, D = m.config().features.dino_channels;
  std::size_t pure = 0, right_class = 0;
  std::vector<std::vector<float>> dino_of(w.scene.instances.size() + 1);
  double same_instance = 0, same_class_other = 0;
  std::size_t n_same = 0, n_other = 0;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    auto img = disc_test::on(policy, frames[k]);
    const auto clip = m.clip(policy, img.view(), W, H, k);
    const auto dino = m.dino(policy, img.view(), W, H, k);
    disc::validate(policy, clip.grid(), "test", true);
    disc::validate(policy, dino.grid(), "test", true);
    const auto f = disc::to_host(policy, clip.features),
               g = disc::to_host(policy, clip.global_embedding);
    const auto dn = disc::to_host(policy, dino.features);
    // Identical to the host backend.
    auto himg = disc_test::on(disc::host{}, frames[k]);
    REQUIRE(f == disc::to_host(disc::host{}, hm.clip(disc::host{}, himg.view(), W, H, k).features));
    REQUIRE(dn
            == disc::to_host(disc::host{}, hm.dino(disc::host{}, himg.view(), W, H, k).features));
    REQUIRE(cosine(g.data(), g.data(), C) == Approx(1.0f));
    // The one instance that covers patch q of layout L, or 0 (background or several).
    auto pure_id = [&](const disc::patch_layout& L, std::size_t q) {
      std::set<std::uint32_t> ids;
      const auto i = static_cast<std::uint32_t>(q / L.grid_cols),
                 j = static_cast<std::uint32_t>(q % L.grid_cols);
      for (auto y = L.row_begin(i); y < L.row_begin(i + 1); ++y)
        for (auto x = L.col_begin(j); x < L.col_begin(j + 1); ++x)
          ids.insert(frames[k][y * W + x]);
      return ids.size() == 1 ? *ids.begin() : 0u;
    };
    const auto L = clip.grid().layout();
    for (std::size_t q = 0; q < L.patch_count(); ++q) {
      REQUIRE(cosine(&f[q * C], &f[q * C], C) == Approx(1.0f).epsilon(1e-5));
      double sq = 0;
      for (std::uint32_t c = 0; c < C; ++c)
        sq += double(f[q * C + c]) * f[q * C + c];
      REQUIRE(sq == Approx(1.0).epsilon(1e-5));
      // Patches covering one object instance: the best-matching text is its class's.
      const std::uint32_t id = pure_id(L, q);
      if (id == 0) continue;
      const std::uint32_t cls = w.scene.class_of(id);
      ++pure;
      std::uint32_t best = 0;
      float best_cos = -2;
      for (std::uint32_t c = 1; c < disc::sim::class_count; ++c) {
        const float s = cosine(&f[q * C], &text[std::size_t{c} * C], C);
        if (s > best_cos) best_cos = s, best = c;
      }
      right_class += best == cls;
    }
    // DINO, on its own (finer) grid: the same instance in another view is closer than other
    // instances of its class.
    const auto LD = dino.grid().layout();
    REQUIRE(LD.grid_rows == m.config().features.dino_grid_rows);
    REQUIRE(LD.grid_cols == m.config().features.dino_grid_cols);
    for (std::size_t q = 0; q < LD.patch_count(); ++q) {
      const std::uint32_t id = pure_id(LD, q);
      if (id == 0) continue;
      const std::uint32_t cls = w.scene.class_of(id);
      const float* d = &dn[q * D];
      if (!dino_of[id].empty()) same_instance += cosine(d, dino_of[id].data(), D), ++n_same;
      for (const auto& other : w.scene.instances)
        if (other.id != id && other.class_id == cls && !dino_of[other.id].empty())
          same_class_other += cosine(d, dino_of[other.id].data(), D), ++n_other;
      dino_of[id].assign(d, d + D);
    }
  }
  REQUIRE(pure > 100);
  INFO("pure patches " << pure << ", text top-1 " << right_class);
  CHECK(right_class >= pure * 9 / 10);
  REQUIRE(n_same > 0);
  REQUIRE(n_other > 0);
  CHECK(same_instance / n_same > 0.8);
  CHECK(same_class_other / n_other < 0.3);
}

TEMPLATE_TEST_CASE("sim models: errors", "[sim][models]", DISC_TEST_POLICIES) {
  using namespace sim_models_test;
  const auto policy = disc_test::make_policy<TestType>();
  const auto& s = small_world().scene;
  const auto m = disc::sim::make_simulated_models(policy, s);
  auto img = disc_test::on(policy, std::vector<std::uint32_t>(W * H, 0));
  disc_test::require_disc_error([&] { (void)m.segment(policy, img.view(), W + 1, H, 0); },
                                "instance has 19200 values but the image has 19320");
  auto bad = std::vector<std::uint32_t>(W * H, 0);
  bad[17] = static_cast<std::uint32_t>(s.instances.size() + 1);
  auto bad_img = disc_test::on(policy, bad);
  disc_test::require_disc_error([&] { (void)m.clip(policy, bad_img.view(), W, H, 0); },
                                "1 pixels hold instance ids above");
  auto tiny = disc_test::on(policy, std::vector<std::uint32_t>(8, 0));
  disc_test::require_disc_error([&] { (void)m.dino(policy, tiny.view(), 4, 2, 0); },
                                "finer than the image");
  disc_test::require_disc_error([&] { (void)m.text_embedding(1000); }, "class id 1000");
  disc::sim::model_config c;
  c.segmenter.merge_probability = 2;
  disc_test::require_disc_error([&] { (void)disc::sim::make_simulated_models(policy, s, c); },
                                "probabilities");
  c = {};
  c.features.clip_channels = 0;
  disc_test::require_disc_error([&] { (void)disc::sim::make_simulated_models(policy, s, c); },
                                "channel counts");
  // An all-background frame: no masks, and a defined (unit) grid.
  const auto r = m.segment(policy, img.view(), W, H, 0);
  CHECK(r.count == 0);
  CHECK(m.text_embedding(disc::sim::class_id::chair).size() == m.config().features.clip_channels);
}

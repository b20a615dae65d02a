// disc::eval object retrieval: ranks, Acc@k and AUC_top-k on hand-made rankings, the cosine
// helpers, object overlaps against brute force on every backend, and the whole HOV-SG
// evaluation on a hand-made scene.
#include "../support/test_support.hpp"

#include <disc/eval.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace eval_retrieval_test {

using disc::vec3f;

/// `objects` point sets of random sizes (some empty) around random centres, in CSR form.
inline std::vector<vec3f> random_objects(std::size_t objects, std::uint64_t seed,
                                         std::vector<std::size_t>& offsets) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<vec3f> points;
  offsets = {0};
  for (std::size_t o = 0; o < objects; ++o) {
    const std::size_t n = rng() % 7 == 0 ? 0 : 1 + rng() % 150;
    const vec3f c{2 * u(rng), 2 * u(rng), u(rng)};
    const float spread = 0.05f + 0.3f * u(rng);
    for (std::size_t i = 0; i < n; ++i)
      points.push_back({c.x + spread * u(rng), c.y + spread * u(rng), c.z + spread * u(rng)});
    offsets.push_back(points.size());
  }
  return points;
}

inline float d2(vec3f a, vec3f b) {
  const float dx = b.x - a.x, dy = b.y - a.y, dz = b.z - a.z;
  return (dx * dx + dy * dy) + dz * dz;
}

/// The notes' overlap, directly: per pair with intersecting boxes, the larger directional
/// fraction of points with a point of the other object within r.
inline std::vector<double> brute_overlaps(const std::vector<vec3f>& p,
                                          const std::vector<std::size_t>& po,
                                          const std::vector<vec3f>& g,
                                          const std::vector<std::size_t>& go, float r) {
  const std::size_t np = po.size() - 1, ng = go.size() - 1;
  auto box = [](const std::vector<vec3f>& pts, std::size_t b, std::size_t e) {
    disc::aabb<float> x = disc::aabb<float>::empty();
    for (std::size_t i = b; i < e; ++i)
      x = disc::expand(x, pts[i]);
    return x;
  };
  auto fraction = [&](const std::vector<vec3f>& a, std::size_t ab, std::size_t ae,
                      const std::vector<vec3f>& b, std::size_t bb, std::size_t be) {
    std::size_t hit = 0;
    for (std::size_t i = ab; i < ae; ++i) {
      bool any = false;
      for (std::size_t j = bb; j < be && !any; ++j)
        any = d2(a[i], b[j]) <= r * r;
      hit += any;
    }
    return ae == ab ? 0.0 : static_cast<double>(hit) / static_cast<double>(ae - ab);
  };
  std::vector<double> out(np * ng, 0.0);
  for (std::size_t a = 0; a < np; ++a) {
    for (std::size_t b = 0; b < ng; ++b) {
      if (!disc::intersects(box(p, po[a], po[a + 1]), box(g, go[b], go[b + 1]))) continue;
      out[a * ng + b] = std::max(fraction(p, po[a], po[a + 1], g, go[b], go[b + 1]),
                                 fraction(g, go[b], go[b + 1], p, po[a], po[a + 1]));
    }
  }
  return out;
}

}  // namespace eval_retrieval_test

TEST_CASE("Acc@k and AUC_top-k on hand-made ranks", "[eval][retrieval]") {
  const std::vector<std::size_t> ranks = {1, 15, 0, 31};  // 0: the class was not ranked
  const auto s = disc::eval::retrieval_metrics(ranks, 35);
  CHECK(s.ks == std::vector<std::size_t>{5, 10, 25, 100, 250, 500});
  CHECK(s.accuracy == std::vector<double>{0.25, 0.25, 0.5, 0.75, 0.75, 0.75});
  // k = 0, 10, 20, 30: Acc = 0, 1/4, 2/4, 2/4; trapezoids 10 (1/8 + 3/8 + 1/2) = 10.
  CHECK(s.auc == Approx(10.0 / 35));
  CHECK(s.queries == 4);
  const std::vector<std::size_t> perfect(7, 1);
  CHECK(disc::eval::retrieval_metrics(perfect, 1624).auc == Approx(1615.0 / 1624));
  CHECK(disc::eval::retrieval_metrics(perfect, 1630).auc
        == Approx(1615.0 / 1630));                               // 1630 excluded
  CHECK(disc::eval::retrieval_metrics(perfect, 10).auc == 0.0);  // no multiple of 10 below 10
  const std::vector<std::size_t> worst(3, 1624);
  CHECK(disc::eval::retrieval_metrics(worst, 1624).auc == 0.0);
  const auto custom = disc::eval::retrieval_metrics(ranks, 35, {1, 15, 31, 35}, 5);
  CHECK(custom.accuracy == std::vector<double>{0.25, 0.5, 0.75, 0.75});
  // k = 0, 5, ..., 30: Acc = 0, .25, .25, .5, .5, .5, .5
  CHECK(custom.auc == Approx(5 * (0.125 + 0.25 + 0.375 + 0.5 + 0.5 + 0.5) / 35));
  const auto empty = disc::eval::retrieval_metrics({}, 35);
  CHECK(std::isnan(empty.auc));
  CHECK(std::isnan(empty.accuracy[0]));
  disc_test::require_disc_error([&] { (void)disc::eval::retrieval_metrics(ranks, 30); },
                                "rank 31 of query 3 exceeds the 30 classes");
  disc_test::require_disc_error([&] { (void)disc::eval::retrieval_metrics(ranks, 35, {5}, 0); },
                                "step must be at least 1");
}

TEST_CASE("ranks from rankings and from scores", "[eval][retrieval]") {
  const std::vector<std::int32_t> ranking = {3, 1, 2};
  CHECK(disc::eval::rank_in(ranking, 2) == 3);
  CHECK(disc::eval::rank_in(ranking, 3) == 1);
  CHECK(disc::eval::rank_in(ranking, 0) == 0);
  const std::vector<double> scores = {0.5, 0.9, 0.5, 0.1};
  CHECK(disc::eval::rank_of(scores, 1) == 1);
  CHECK(disc::eval::rank_of(scores, 0) == 2);  // tie with class 2: the smaller id first
  CHECK(disc::eval::rank_of(scores, 2) == 3);
  CHECK(disc::eval::rank_of(scores, 3) == 4);
  disc_test::require_disc_error([&] { (void)disc::eval::rank_of(scores, 4); },
                                "class 4 is outside [0, 4)");
  const std::vector<double> nan = {0.5, std::nan("")};
  disc_test::require_disc_error([&] { (void)disc::eval::rank_of(nan, 0); }, "score 1 is NaN");
}

TEST_CASE("cosine matrix and classification with allowed classes", "[eval][retrieval]") {
  const std::vector<float> features = {2, 0, 0, 0, 1, 1};  // (2, 0), (0, 0), (1, 1)
  const std::vector<float> text = {1, 0, 0, 3, -1, 0};     // (1, 0), (0, 3), (-1, 0)
  const auto s = disc::eval::cosine_matrix(features, text, 2);
  REQUIRE(s.size() == 9);
  CHECK(s[0] == Approx(1.0));
  CHECK(s[1] == 0.0);
  CHECK(s[2] == Approx(-1.0));
  CHECK(s[3] == 0.0);  // zero row
  CHECK(s[7] == Approx(std::sqrt(0.5)));
  CHECK(disc::eval::classify_by_cosine(features, text, 2) == std::vector<std::int32_t>{0, 0, 0});
  const std::vector<std::uint8_t> allowed = {0, 1, 1};
  CHECK(disc::eval::classify_by_cosine(features, text, 2, allowed)
        == std::vector<std::int32_t>{1, 1, 1});
  const std::vector<std::uint8_t> none = {0, 0, 0};
  CHECK(disc::eval::classify_by_cosine(features, text, 2, none)
        == std::vector<std::int32_t>{-1, -1, -1});
  const std::vector<float> bad = {1, std::numeric_limits<float>::infinity()};
  disc_test::require_disc_error([&] { (void)disc::eval::cosine_matrix(bad, text, 2); },
                                "features value 1 is not finite");
  disc_test::require_disc_error([&] { (void)disc::eval::cosine_matrix(features, text, 4); },
                                "multiples of dims = 4");
}

TEMPLATE_TEST_CASE("object overlaps match brute force", "[eval][retrieval]", DISC_TEST_POLICIES) {
  using namespace eval_retrieval_test;
  auto policy = disc_test::make_policy<TestType>();
  for (std::size_t trial = 0; trial < 6; ++trial) {
    std::vector<std::size_t> po, go;
    const auto p = random_objects(trial == 0 ? 0 : 3 + 5 * trial, 10 + trial, po);
    const auto g = random_objects(trial == 1 ? 0 : 4 + 4 * trial, 20 + trial, go);
    for (float r : {0.02f, 0.1f}) {
      INFO("trial " << trial << ", radius " << r);
      const auto got = disc::eval::object_overlaps(policy, disc_test::on(policy, p), po,
                                                   disc_test::on(policy, g), go, r);
      CHECK(got == brute_overlaps(p, po, g, go, r));
    }
  }
  const std::vector<vec3f> pts = {{0, 0, 0}, {1, 1, 1}};
  const std::vector<std::size_t> bad_offsets = {0, 1};
  disc_test::require_disc_error(
      [&] {
        (void)disc::eval::object_overlaps(policy, disc_test::on(policy, pts), bad_offsets,
                                          disc_test::on(policy, pts), bad_offsets);
      },
      "pred offsets must start at 0 and end at the point count 2");
  const std::vector<std::size_t> ok = {0, 2};
  disc_test::require_disc_error(
      [&] {
        (void)disc::eval::object_overlaps(policy, disc_test::on(policy, pts), ok,
                                          disc_test::on(policy, pts), ok, -1.0);
      },
      "radius must be finite and >= 0");
}

TEST_CASE("HOV-SG retrieval on a hand-made scene", "[eval][retrieval]") {
  // 3 predicted x 2 ground-truth objects; matching (0, 0) and (1, 1); object 2 unmatched.
  const std::vector<double> overlaps = {0.9, 0.1, 0.2, 0.8, 0.0, 0.0};
  const std::vector<float> pred_features = {1, 0.1f, 1, 0, 0, 1};
  const std::vector<float> text = {1, 0, 0, 1, 1, 1, -1, 0};  // 4 classes
  const std::vector<std::int32_t> gt_classes = {0, 1};
  const auto r = disc::eval::evaluate_retrieval(overlaps, 3, 2, pred_features, text, 2, gt_classes,
                                                {1, 2, 3}, 1);
  REQUIRE(r.pairs.size() == 2);
  CHECK(r.pairs[0].pred == 0);
  CHECK(r.pairs[0].gt == 0);
  CHECK(r.pairs[0].overlap == 0.9);
  CHECK(r.pairs[0].rank == 1);
  CHECK(r.pairs[1].pred == 1);
  CHECK(r.pairs[1].gt == 1);
  CHECK(r.pairs[1].rank == 3);  // (1, 0) against class 1 (0, 1): below (1, 0) and (1, 1)
  CHECK(r.scores.accuracy == std::vector<double>{0.5, 0.5, 1.0});
  // step 1, K = 4: k = 0..3, Acc = 0, .5, .5, 1
  CHECK(r.scores.auc == Approx((0.25 + 0.5 + 0.75) / 4));
  SECTION("zero-overlap pairs count: every one of min(P, G) pairs") {
    const std::vector<double> zero = {0.0, 0.0};
    const auto z =
        disc::eval::evaluate_retrieval(zero, 1, 2, {pred_features.data(), 2}, text, 2, gt_classes);
    CHECK(z.pairs.size() == 1);
    CHECK(z.scores.queries == 1);
  }
  SECTION("errors") {
    const std::vector<std::int32_t> bad = {0, 4};
    disc_test::require_disc_error(
        [&] { (void)disc::eval::evaluate_retrieval(overlaps, 3, 2, pred_features, text, 2, bad); },
        "class 4 of ground-truth object 1 is outside [0, 4)");
    disc_test::require_disc_error(
        [&] {
          (void)disc::eval::evaluate_retrieval(overlaps, 2, 3, pred_features, text, 2, gt_classes);
        },
        "pred_features has 6 values, not 2 x dims");
  }
}

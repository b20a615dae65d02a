// disc::eval nearest-neighbour association against brute force on every backend: seeded random
// sets, exact ties on a grid, duplicates, radii, empty sets and bad input; label votes; and the
// protocols' point-cloud confusion matrices against a per-point reference.
#include "../support/test_support.hpp"

#include <disc/eval.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <utility>
#include <vector>

namespace eval_association_test {

using disc::vec3f;

/// `n` points: uniform in [0, 10)^3, or (grid) on a coarse lattice of multiples of 0.25 where
/// float distances are exact and ties and duplicates are common.
inline std::vector<vec3f> random_points(std::size_t n, std::uint64_t seed, bool grid) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 10.0f);
  std::vector<vec3f> out(n);
  for (auto& p : out) {
    if (grid) {
      p = {0.25f * float(rng() % 8), 0.25f * float(rng() % 8), 0.25f * float(rng() % 8)};
    } else {
      p = {u(rng), u(rng), u(rng)};
    }
  }
  return out;
}

inline float d2(vec3f a, vec3f b) {
  const float dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
  return (dx * dx + dy * dy) + dz * dz;
}

/// The k nearest (distance, index) pairs by full sort, padded, radius applied.
inline std::pair<std::vector<std::uint32_t>, std::vector<float>> brute_force(
    const std::vector<vec3f>& q, const std::vector<vec3f>& r, std::size_t k, double radius) {
  std::vector<std::uint32_t> idx(q.size() * k, disc::eval::no_neighbour);
  std::vector<float> dist(q.size() * k, std::numeric_limits<float>::infinity());
  const auto rf = static_cast<float>(radius);
  for (std::size_t i = 0; i < q.size(); ++i) {
    std::vector<std::pair<float, std::uint32_t>> all;
    for (std::size_t j = 0; j < r.size(); ++j)
      all.emplace_back(d2(q[i], r[j]), static_cast<std::uint32_t>(j));
    std::sort(all.begin(), all.end());
    std::size_t out = 0;
    for (std::size_t j = 0; j < all.size() && j < k; ++j) {
      if (!(all[j].first <= rf * rf)) break;
      idx[i * k + out] = all[j].second;
      dist[i * k + out] = all[j].first;
      ++out;
    }
  }
  return {idx, dist};
}

/// The majority of the non-negative labels, ties to the smaller, -1 if none.
inline std::int32_t majority(const std::vector<std::int32_t>& labels) {
  std::int32_t best = -1;
  long best_count = 0;
  for (auto l : labels) {
    if (l < 0) continue;
    const long c = std::count(labels.begin(), labels.end(), l);
    if (c > best_count || (c == best_count && l < best)) best = l, best_count = c;
  }
  return best;
}

}  // namespace eval_association_test

TEMPLATE_TEST_CASE("find_nearest matches brute force", "[eval][association]", DISC_TEST_POLICIES) {
  using namespace eval_association_test;
  auto policy = disc_test::make_policy<TestType>();
  const double inf = std::numeric_limits<double>::infinity();
  struct config {
    std::size_t queries, reference, k;
    double radius;
    bool grid;
  };
  const std::vector<config> configs = {
      {0, 0, 1, inf, false},       {5, 0, 3, inf, false},     {0, 9, 1, inf, false},
      {1, 1, 1, inf, false},       {700, 1, 4, inf, false},   {2000, 3000, 1, inf, false},
      {2000, 3000, 5, inf, false}, {600, 800, 5, 0.6, false}, {1500, 900, 1, inf, true},
      {1500, 900, 5, inf, true},   {800, 600, 7, 0.25, true}, {300, 2000, 5, 0.0, true},
      {50, 4, 9, inf, true}};
  std::uint64_t seed = 11;
  for (const auto& c : configs) {
    INFO(c.queries << " queries, " << c.reference << " reference, k " << c.k << ", radius "
                   << c.radius << (c.grid ? ", grid" : ""));
    const auto q = random_points(c.queries, seed++, c.grid);
    const auto r = random_points(c.reference, seed++, c.grid);
    const auto nb = disc::eval::find_nearest(policy, disc_test::on(policy, q),
                                             disc_test::on(policy, r), c.k, c.radius);
    CHECK(nb.k == c.k);
    CHECK(nb.queries == c.queries);
    CHECK(nb.reference_size == c.reference);
    const auto [idx, dist] = brute_force(q, r, c.k, c.radius);
    CHECK(disc::to_host(policy, nb.indices) == idx);
    CHECK(disc::to_host(policy, nb.distances) == dist);
  }
}

TEMPLATE_TEST_CASE("find_nearest on duplicates, doubles and bad input", "[eval][association]",
                   DISC_TEST_POLICIES) {
  using namespace eval_association_test;
  auto policy = disc_test::make_policy<TestType>();
  SECTION("duplicated reference points tie to the smaller index") {
    const std::vector<vec3f> r = {{1, 1, 1}, {0, 0, 0}, {1, 1, 1}, {1, 1, 1}, {0, 0, 0}};
    const std::vector<vec3f> q = {{1, 1, 1}, {0.4f, 0.4f, 0.4f}, {0.6f, 0.6f, 0.6f}};
    const auto nb =
        disc::eval::find_nearest(policy, disc_test::on(policy, q), disc_test::on(policy, r), 3);
    CHECK(disc::to_host(policy, nb.indices)
          == std::vector<std::uint32_t>{0, 2, 3, 1, 4, 0, 0, 2, 3});
  }
  SECTION("double points") {
    const std::vector<disc::vec3d> r = {{0, 0, 0}, {1, 0, 0}, {0, 2, 0}};
    const std::vector<disc::vec3d> q = {{0.9, 0, 0}, {0, 1.2, 0}, {5, 5, 5}};
    const auto nb = disc::eval::find_nearest(policy, disc_test::on(policy, q),
                                             disc_test::on(policy, r), 1, 1.0);
    CHECK(disc::to_host(policy, nb.indices)
          == std::vector<std::uint32_t>{1, 2, disc::eval::no_neighbour});
    CHECK(disc::to_host(policy, nb.distances)[0] == Approx(0.01));
  }
  SECTION("errors") {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    auto good = disc_test::on(policy, std::vector<vec3f>{{0, 0, 0}, {1, 1, 1}});
    auto bad = disc_test::on(policy, std::vector<vec3f>{{0, 0, 0}, {1, 1, 1}, {0, nan, 0}});
    auto worse = disc_test::on(policy, std::vector<vec3f>{{inf, 0, 0}});
    using disc::eval::find_nearest;
    disc_test::require_disc_error([&] { (void)find_nearest(policy, bad, good); },
                                  "query point 2 has a coordinate that is NaN");
    disc_test::require_disc_error([&] { (void)find_nearest(policy, good, worse); },
                                  "reference point 0");
    disc_test::require_disc_error([&] { (void)find_nearest(policy, good, good, 0); },
                                  "k must be at least 1");
    disc_test::require_disc_error([&] { (void)find_nearest(policy, good, good, 1, -1.0); },
                                  "radius must be >= 0");
    disc_test::require_disc_error([&] { (void)find_nearest(policy, good, good, 1, double(nan)); },
                                  "radius");
  }
}

TEMPLATE_TEST_CASE("neighbour_labels votes like the reference", "[eval][association]",
                   DISC_TEST_POLICIES) {
  using namespace eval_association_test;
  auto policy = disc_test::make_policy<TestType>();
  for (std::size_t k : {std::size_t{1}, std::size_t{2}, std::size_t{5}, std::size_t{8}}) {
    const auto q = random_points(1200, 100 + k, true);
    const auto r = random_points(500, 200 + k, true);
    auto labels = disc_test::random_integers<std::int32_t>(r.size(), 300 + k, -1, 3);
    const auto nb = disc::eval::find_nearest(policy, disc_test::on(policy, q),
                                             disc_test::on(policy, r), k, 0.5);
    const auto voted = disc::to_host(
        policy, disc::eval::neighbour_labels(policy, nb, disc_test::on(policy, labels)));
    const auto [idx, dist] = brute_force(q, r, k, 0.5);
    std::vector<std::int32_t> expected(q.size());
    for (std::size_t i = 0; i < q.size(); ++i) {
      std::vector<std::int32_t> l;
      for (std::size_t j = 0; j < k; ++j)
        if (idx[i * k + j] != disc::eval::no_neighbour) l.push_back(labels[idx[i * k + j]]);
      expected[i] = majority(l);
    }
    CHECK(voted == expected);
  }
  const auto nb =
      disc::eval::find_nearest(policy, disc_test::on(policy, std::vector<vec3f>{{0, 0, 0}}),
                               disc_test::on(policy, std::vector<vec3f>{{0, 0, 0}, {1, 0, 0}}));
  disc_test::require_disc_error(
      [&] {
        (void)disc::eval::neighbour_labels(policy, nb,
                                           disc_test::on(policy, std::vector<std::int32_t>{1}));
      },
      "labels has 1 elements but the reference set has 2");
}

TEMPLATE_TEST_CASE("point_cloud_confusion follows each protocol's direction", "[eval][association]",
                   DISC_TEST_POLICIES) {
  using namespace eval_association_test;
  auto policy = disc_test::make_policy<TestType>();
  const int classes = 5;
  const auto gt = random_points(1500, 1, false);
  const auto pred = random_points(1100, 2, false);
  auto gt_labels = disc_test::random_integers<std::int32_t>(gt.size(), 3, -1, classes - 2);
  const auto pred_labels = disc_test::random_integers<std::int32_t>(pred.size(), 4, -1, 3);
  gt_labels[17] = classes - 1;  // present in the cloud; no predicted point may reach it
  for (double radius : {std::numeric_limits<double>::infinity(), 0.4}) {
    const auto cg = disc::eval::point_cloud_confusion(
        policy, disc_test::on(policy, gt), disc_test::on(policy, gt_labels),
        disc_test::on(policy, pred), disc_test::on(policy, pred_labels), classes,
        disc::eval::protocol::conceptgraphs, {0, radius});
    const auto hv = disc::eval::point_cloud_confusion(
        policy, disc_test::on(policy, gt), disc_test::on(policy, gt_labels),
        disc_test::on(policy, pred), disc_test::on(policy, pred_labels), classes,
        disc::eval::protocol::hovsg, {0, radius});
    disc::eval::confusion_matrix cg_ref(classes), hv_ref(classes);
    const auto to_gt = brute_force(pred, gt, 1, radius).first;
    for (std::size_t i = 0; i < pred.size(); ++i) {
      const std::int32_t g = to_gt[i] == disc::eval::no_neighbour ? -1 : gt_labels[to_gt[i]];
      if (g >= 0) cg_ref.add(static_cast<std::size_t>(g), pred_labels[i]);
    }
    const auto to_pred = brute_force(gt, pred, 5, radius).first;
    for (std::size_t i = 0; i < gt.size(); ++i) {
      std::vector<std::int32_t> l;
      for (std::size_t j = 0; j < 5; ++j)
        if (to_pred[i * 5 + j] != disc::eval::no_neighbour)
          l.push_back(pred_labels[to_pred[i * 5 + j]]);
      if (gt_labels[i] >= 0) hv_ref.add(static_cast<std::size_t>(gt_labels[i]), majority(l));
    }
    for (int c = 0; c < classes; ++c) {
      cg_ref.mark_present(static_cast<std::size_t>(c));
      hv_ref.mark_present(static_cast<std::size_t>(c));
    }
    CHECK(cg == cg_ref);
    CHECK(hv == hv_ref);
  }
  disc_test::require_disc_error(
      [&] {
        (void)disc::eval::point_cloud_confusion(
            policy, disc_test::on(policy, gt), disc_test::on(policy, pred_labels),
            disc_test::on(policy, pred), disc_test::on(policy, pred_labels), classes);
      },
      "gt_labels has 1100 elements but gt_points has 1500");
  disc_test::require_disc_error(
      [&] {
        (void)disc::eval::point_cloud_confusion(
            policy, disc_test::on(policy, gt), disc_test::on(policy, gt_labels),
            disc_test::on(policy, pred), disc_test::on(policy, pred_labels), 3);
      },
      "is outside [-1, 3)");
}

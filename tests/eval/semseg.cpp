// disc::eval confusion matrices and mAcc / mIoU / fmIoU: bulk counting against brute force on
// every backend, hand-computed matrices under both protocols, and seeded random scenes against a
// straightforward per-point implementation of each protocol (labels missing from the prediction,
// classes absent from the ground truth, everything excluded, empty scenes).
#include "../support/test_support.hpp"

#include <disc/eval.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <vector>

namespace eval_semseg_test {

using disc::eval::protocol;

/// One scene's per-point labels and the classes present in its full ground-truth cloud.
struct scene_labels {
  std::vector<std::int32_t> gt, pred;
  std::set<std::int32_t> present;
};

struct figures {
  double macc, miou, fmiou;
};

inline bool in(const std::set<std::int32_t>& s, std::int32_t v) {
  return s.count(v) != 0;
}

/// ConceptGraphs, read off the notes point by point: keep the classes present and not excluded;
/// drop points whose ground truth is not kept, or whose prediction is another class not kept.
inline figures conceptgraphs_reference(const std::vector<scene_labels>& scenes,
                                       const std::set<std::int32_t>& excluded, int classes,
                                       bool pooled) {
  std::set<std::int32_t> kept;
  for (const auto& s : scenes) {
    for (int c = 0; c < classes; ++c) {
      const bool has_points = std::count(s.gt.begin(), s.gt.end(), c) > 0;
      if (!in(excluded, c) && (pooled ? has_points : in(s.present, c))) kept.insert(c);
    }
  }
  double n = 0, sum_iou = 0, sum_rec = 0, weighted = 0, total = 0;
  for (int c : kept) {
    double tp = 0, row = 0, col = 0;
    for (const auto& s : scenes) {
      for (std::size_t i = 0; i < s.gt.size(); ++i) {
        const int g = s.gt[i], p = s.pred[i];
        if (!in(kept, g) || (p >= 0 && !in(kept, p))) continue;
        tp += g == c && p == c;
        row += g == c;
        col += p == c;
      }
    }
    const double iou = tp / std::max(1.0, row + col - tp);
    sum_iou += iou;
    sum_rec += tp / std::max(1.0, row);
    weighted += iou * row;
    total += row;
    ++n;
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (n == 0) return {nan, nan, nan};
  return {sum_rec / n, sum_iou / n, weighted / std::max(1.0, total)};
}

/// HOV-SG for one scene, from the notes.
inline figures hovsg_reference(const scene_labels& s, const std::set<std::int32_t>& ignored,
                               int classes) {
  double sum_iou = 0, sum_rec = 0, weighted = 0, n_gt = 0, labelled = 0, ignored_points = 0;
  for (std::size_t i = 0; i < s.gt.size(); ++i) {
    labelled += s.gt[i] >= 0;
    ignored_points += in(ignored, s.gt[i]);
  }
  for (int c = 0; c < classes; ++c) {
    if (in(ignored, c)) continue;
    double tp = 0, t = 0, p = 0;
    for (std::size_t i = 0; i < s.gt.size(); ++i) {
      if (s.gt[i] < 0) continue;
      tp += s.gt[i] == c && s.pred[i] == c;
      t += s.gt[i] == c;
      p += s.pred[i] == c;
    }
    if (t + p > 0) sum_iou += tp / (t + p - tp);
    if (t > 0) {
      ++n_gt;
      sum_rec += tp / t;
      weighted += t * tp / (t + p - tp);
    }
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (n_gt == 0) return {nan, nan, nan};
  return {sum_rec / n_gt, sum_iou / n_gt, weighted / (labelled - ignored_points)};
}

inline figures hovsg_all_reference(const std::vector<scene_labels>& scenes,
                                   const std::set<std::int32_t>& ignored, int classes) {
  figures sum{0, 0, 0};
  int n = 0;
  for (const auto& s : scenes) {
    const auto f = hovsg_reference(s, ignored, classes);
    if (std::isnan(f.miou)) continue;
    sum.macc += f.macc, sum.miou += f.miou, sum.fmiou += f.fmiou, ++n;
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (n == 0) return {nan, nan, nan};
  return {sum.macc / n, sum.miou / n, sum.fmiou / n};
}

inline void check_same(double a, double b) {
  if (std::isnan(b)) {
    CHECK(std::isnan(a));
  } else {
    CHECK(a == Approx(b).margin(1e-12));
  }
}
inline void check_figures(const disc::eval::semseg_scores& s, const figures& f) {
  check_same(s.macc, f.macc);
  check_same(s.miou, f.miou);
  check_same(s.fmiou, f.fmiou);
}

/// A random scene: ground truth over `gt_classes`, predictions over `pred_classes` (each may
/// miss classes), some unlabelled points on both sides; `extra_present` classes are present in
/// the cloud but reached by no point.
inline scene_labels random_scene(std::size_t n, int classes, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<std::int32_t> gt_classes, pred_classes;
  for (int c = 0; c < classes; ++c) {
    if (rng() % 3 != 0) gt_classes.push_back(c);
    if (rng() % 3 != 0) pred_classes.push_back(c);
  }
  scene_labels s;
  for (std::size_t i = 0; i < n; ++i) {
    auto pick = [&](const std::vector<std::int32_t>& from) {
      return from.empty() || rng() % 10 == 0 ? -1 : from[rng() % from.size()];
    };
    const std::int32_t g = pick(gt_classes);
    // Correlated predictions, so that IoUs are not all near zero.
    std::int32_t p = rng() % 2 == 0 && g >= 0 ? g : pick(pred_classes);
    s.gt.push_back(g);
    s.pred.push_back(p);
    if (g >= 0) s.present.insert(g);
  }
  if (classes > 0 && rng() % 2 == 0) s.present.insert(static_cast<std::int32_t>(rng() % classes));
  return s;
}

template <class P>
disc::eval::confusion_matrix matrix_of(const P& policy, const scene_labels& s, int classes) {
  auto m = disc::eval::confusion(policy, disc_test::on(policy, s.gt), disc_test::on(policy, s.pred),
                                 static_cast<std::size_t>(classes));
  for (auto c : s.present)
    m.mark_present(static_cast<std::size_t>(c));
  return m;
}

/// The small matrix of the hand-computed cases: 3 classes, rows
/// [3 1 0 | 0], [0 2 1 | 0], [1 0 0 | 1] (last: unpredicted), plus 2 unlabelled-GT points.
inline scene_labels hand_scene() {
  scene_labels s;
  auto add = [&](int g, int p, int times) {
    for (int i = 0; i < times; ++i)
      s.gt.push_back(g), s.pred.push_back(p);
  };
  add(0, 0, 3);
  add(0, 1, 1);
  add(1, 1, 2);
  add(1, 2, 1);
  add(2, 0, 1);
  add(2, -1, 1);
  add(-1, 2, 2);
  s.present = {0, 1, 2};
  return s;
}

}  // namespace eval_semseg_test

TEMPLATE_TEST_CASE("confusion counts match brute force", "[eval]", DISC_TEST_POLICIES) {
  using namespace eval_semseg_test;
  auto policy = disc_test::make_policy<TestType>();
  for (std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{33}, std::size_t{100001}}) {
    for (int classes : {1, 7, 200}) {
      const auto s = random_scene(n, classes, n * 31 + static_cast<std::uint64_t>(classes));
      const auto m =
          disc::eval::confusion(policy, disc_test::on(policy, s.gt), disc_test::on(policy, s.pred),
                                static_cast<std::size_t>(classes));
      disc::eval::confusion_matrix expected(static_cast<std::size_t>(classes));
      for (std::size_t i = 0; i < n; ++i)
        if (s.gt[i] >= 0) expected.add(static_cast<std::size_t>(s.gt[i]), s.pred[i]);
      CHECK(m == expected);
      std::uint64_t labelled = 0;
      for (auto g : s.gt)
        labelled += g >= 0;
      CHECK(m.total() == labelled);
    }
  }
}

TEMPLATE_TEST_CASE("confusion rejects bad labels and sizes", "[eval]", DISC_TEST_POLICIES) {
  auto policy = disc_test::make_policy<TestType>();
  auto ok = disc_test::on(policy, std::vector<std::int32_t>{0, 1, 2});
  auto big = disc_test::on(policy, std::vector<std::int32_t>{0, 3, 1});
  auto neg = disc_test::on(policy, std::vector<std::int32_t>{0, 1, -2});
  auto two = disc_test::on(policy, std::vector<std::int32_t>{0, 1});
  disc_test::require_disc_error([&] { (void)disc::eval::confusion(policy, ok, big, 3); },
                                "pred label 3 at index 1 is outside [-1, 3)");
  disc_test::require_disc_error([&] { (void)disc::eval::confusion(policy, neg, ok, 3); },
                                "gt label -2 at index 2");
  disc_test::require_disc_error([&] { (void)disc::eval::confusion(policy, ok, two, 3); },
                                "gt has 3 elements but pred has 2");
  disc_test::require_disc_error([&] { (void)disc::eval::confusion(policy, ok, ok, 0); },
                                "classes must be in [1, 65536)");
#if DISC_HAS_CUDA
  if constexpr (disc::is_cuda_policy_v<TestType>) {
    const std::vector<std::int32_t> host_labels{0, 1, 2};
    disc_test::require_disc_error([&] { (void)disc::eval::confusion(policy, host_labels, ok, 3); },
                                  "host memory");
  }
#endif
}

TEST_CASE("hand-computed matrix under both protocols", "[eval]") {
  using namespace eval_semseg_test;
  const auto s = hand_scene();
  const auto m = matrix_of(disc::host{}, s, 3);
  REQUIRE(m.row_sum(0) == 4);
  REQUIRE(m.row_sum(1) == 3);
  REQUIRE(m.row_sum(2) == 2);
  REQUIRE(m.column_sum(0) == 4);
  REQUIRE(m.column_sum(2) == 1);
  REQUIRE(m(2, disc::eval::unlabelled) == 1);
  REQUIRE(m.total() == 9);
  using disc::eval::semseg_scores_of;
  SECTION("conceptgraphs, nothing excluded") {
    const auto r = semseg_scores_of(m);
    CHECK(r.iou[0] == Approx(3.0 / 5));
    CHECK(r.iou[1] == Approx(2.0 / 4));
    CHECK(r.iou[2] == 0.0);
    CHECK(r.recall[0] == Approx(0.75));
    CHECK(r.recall[1] == Approx(2.0 / 3));
    CHECK(r.recall[2] == 0.0);
    CHECK(r.miou == Approx(1.1 / 3));
    CHECK(r.macc == Approx((0.75 + 2.0 / 3) / 3));
    CHECK(r.fmiou == Approx(3.9 / 9));
    CHECK(r.classes_counted == 3);
    CHECK(r.points == 9);
  }
  SECTION("conceptgraphs, class 2 excluded: its row and column are cut out") {
    const auto r = semseg_scores_of(m, {protocol::conceptgraphs, {2}});
    CHECK(r.iou[0] == Approx(3.0 / 4));  // row 0 = 4, column 0 = 3 without the class-2 row
    CHECK(r.iou[1] == Approx(2.0 / 3));  // row 1 = 2 without the point predicted as 2
    CHECK(r.recall[1] == 1.0);
    CHECK(std::isnan(r.iou[2]));
    CHECK(r.counted == std::vector<std::uint8_t>{1, 1, 0});
    CHECK(r.miou == Approx((0.75 + 2.0 / 3) / 2));
    CHECK(r.macc == Approx(0.875));
    CHECK(r.fmiou == Approx((0.75 * 4 + 2.0 / 3 * 2) / 6));
    CHECK(r.points == 6);
  }
  SECTION("hovsg, class 2 ignored: its points still count against class 0") {
    const auto r = semseg_scores_of(m, {protocol::hovsg, {2}});
    CHECK(r.iou[0] == Approx(0.6));
    CHECK(r.iou[1] == Approx(0.5));
    CHECK(std::isnan(r.iou[2]));
    CHECK(r.miou == Approx(0.55));
    CHECK(r.macc == Approx((0.75 + 2.0 / 3) / 2));
    CHECK(r.fmiou == Approx(3.9 / 7));
    CHECK(r.points == 7);
  }
  SECTION("hovsg: a predicted-only class adds 0 to the IoU sum and not to the count") {
    auto s4 = s;
    s4.gt.push_back(0);
    s4.pred.push_back(3);
    const auto m4 = matrix_of(disc::host{}, s4, 4);
    const auto r = semseg_scores_of(m4, {protocol::hovsg, {}});
    CHECK(r.iou[3] == 0.0);
    CHECK(std::isnan(r.recall[3]));
    CHECK(r.classes_counted == 3);
    CHECK(r.miou == Approx((3.0 / 6 + 0.5 + 0.0) / 3));
    // conceptgraphs: class 3 is not present in the ground truth, so its column is cut out.
    const auto c = semseg_scores_of(m4);
    CHECK(std::isnan(c.iou[3]));
    CHECK(c.iou[0] == Approx(3.0 / 5));
  }
  SECTION("conceptgraphs: a class present in the cloud but reached by no point scores 0") {
    auto m4 = disc::eval::confusion(disc::host{}, s.gt, s.pred, 4);
    m4.mark_present(3);
    const auto r = semseg_scores_of(m4);
    CHECK(r.classes_counted == 4);
    CHECK(r.iou[3] == 0.0);
    CHECK(r.miou == Approx(1.1 / 4));
    const std::vector<disc::eval::confusion_matrix> one{m4};
    CHECK(disc::eval::evaluate_semseg(one).all.classes_counted == 3);  // pooled: nonzero rows
  }
  SECTION("everything excluded, or no points: NaN means") {
    for (auto kind : {protocol::conceptgraphs, protocol::hovsg}) {
      const auto r = semseg_scores_of(m, {kind, {0, 1, 2}});
      CHECK(r.classes_counted == 0);
      CHECK(std::isnan(r.miou));
      CHECK(std::isnan(r.macc));
      CHECK(std::isnan(r.fmiou));
      const auto e = semseg_scores_of(disc::eval::confusion_matrix(3), {kind, {}});
      CHECK(std::isnan(e.miou));
      const auto none = disc::eval::evaluate_semseg({}, {kind, {}});
      CHECK(none.scenes.empty());
      CHECK(std::isnan(none.all.miou));
    }
  }
  SECTION("excluded ids out of range and mismatched scenes are errors") {
    disc_test::require_disc_error(
        [&] {
          (void)semseg_scores_of(m, {protocol::hovsg, {3}});
        },
        "excluded class 3 is outside [0, 3)");
    const std::vector<disc::eval::confusion_matrix> two{m, disc::eval::confusion_matrix(4)};
    disc_test::require_disc_error([&] { (void)disc::eval::evaluate_semseg(two); },
                                  "scenes have 3 and 4 classes");
  }
}

TEMPLATE_TEST_CASE("seeded random scenes match the per-point references", "[eval]",
                   DISC_TEST_POLICIES) {
  using namespace eval_semseg_test;
  auto policy = disc_test::make_policy<TestType>();
  std::mt19937_64 rng(2024);
  for (int trial = 0; trial < 40; ++trial) {
    const int classes = 1 + static_cast<int>(rng() % 12);
    const std::size_t scene_count = trial % 10 == 0 ? 0 : 1 + rng() % 4;
    std::vector<scene_labels> scenes;
    std::vector<disc::eval::confusion_matrix> matrices;
    for (std::size_t s = 0; s < scene_count; ++s) {
      const std::size_t n = trial % 7 == 3 ? 0 : rng() % 3000;
      scenes.push_back(random_scene(n, classes, rng()));
      matrices.push_back(matrix_of(policy, scenes.back(), classes));
    }
    std::set<std::int32_t> excluded;
    const int mode = trial % 5;  // none, some, all excluded
    for (int c = 0; c < classes; ++c)
      if (mode == 4 || (mode > 1 && rng() % 3 == 0)) excluded.insert(c);
    const std::vector<std::int32_t> ex(excluded.begin(), excluded.end());
    INFO("trial " << trial << ", " << classes << " classes, " << scene_count << " scenes");
    const auto cg = disc::eval::evaluate_semseg(matrices, {protocol::conceptgraphs, ex});
    const auto hv = disc::eval::evaluate_semseg(matrices, {protocol::hovsg, ex});
    for (std::size_t s = 0; s < scene_count; ++s) {
      check_figures(cg.scenes[s], conceptgraphs_reference({scenes[s]}, excluded, classes, false));
      check_figures(hv.scenes[s], hovsg_reference(scenes[s], excluded, classes));
    }
    check_figures(cg.all, conceptgraphs_reference(scenes, excluded, classes, true));
    check_figures(hv.all, hovsg_all_reference(scenes, excluded, classes));
  }
}

TEST_CASE("class lists of the protocols by name", "[eval]") {
  const std::vector<std::string> names = {"other",      "Wall",   "wall cabinet", "floor",
                                          "chair",      " door ", "window",       "ceiling",
                                          "background", "table"};
  CHECK(disc::eval::conceptgraphs_excluded(names) == std::vector<std::int32_t>{0, 1, 3, 5, 6, 7});
  CHECK(disc::eval::hovsg_ignored(names) == std::vector<std::int32_t>{1, 2, 3, 5, 6, 7, 8});
  CHECK(disc::eval::hovsg_scannet_ignored() == std::vector<std::int32_t>{0, 1, 7, 8, 20});
}

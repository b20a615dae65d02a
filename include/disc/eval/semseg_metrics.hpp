// Dense 3D semantic segmentation metrics (mAcc, mIoU, fmIoU) from confusion matrices, under the
// two published protocols: ConceptGraphs' (the default; the lineage of the paper's Replica and
// ScanNet table) and HOV-SG's. They differ in which classes count, in what happens to points of
// excluded classes, and in how scenes combine; see docs/api/eval.md.
#pragma once

#include <disc/eval/confusion.hpp>
#include <disc/eval/detail/class_names.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

namespace disc::eval {

/// The published protocols.
enum class protocol {
  /// ConceptGraphs: excluded classes and classes absent from the scene's ground truth are cut
  /// out of the matrix (rows and columns); the means run over the remaining classes; the
  /// all-scenes figure comes from the summed matrices.
  conceptgraphs,
  /// HOV-SG: ignored ground-truth classes leave the means, but predictions on their points still
  /// count against the predicted class; the all-scenes figure is the mean of the scenes'.
  hovsg,
};

constexpr const char* to_string(protocol p) {
  return p == protocol::conceptgraphs ? "conceptgraphs" : "hovsg";
}

/// A protocol and its class list to leave out ("excluded" in ConceptGraphs' words, "ignored" in
/// HOV-SG's); see conceptgraphs_excluded, hovsg_ignored and hovsg_scannet_ignored.
struct semseg_options {
  protocol kind = protocol::conceptgraphs;
  std::vector<std::int32_t> excluded;
};

/// One scene's (or the all-scenes) figures, as fractions in [0, 1]. Per-class `iou` and
/// `recall` hold NaN for classes that have no value under the protocol; `counted[c]` marks the
/// classes whose values enter the means. The means are NaN when no class counts (every class
/// excluded, or no points).
struct semseg_scores {
  double macc = std::numeric_limits<double>::quiet_NaN();
  double miou = std::numeric_limits<double>::quiet_NaN();
  double fmiou = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> iou;
  std::vector<double> recall;
  std::vector<std::uint8_t> counted;
  std::size_t classes_counted = 0;
  /// The points the figures rest on (the protocol's fmIoU denominator).
  std::uint64_t points = 0;
};

/// Per-scene figures and the all-scenes figure.
struct semseg_report {
  std::vector<semseg_scores> scenes;
  semseg_scores all;
};

namespace detail {

inline std::vector<std::uint8_t> excluded_mask(const semseg_options& o, std::size_t classes,
                                               const char* where) {
  std::vector<std::uint8_t> mask(classes, 0);
  for (std::int32_t c : o.excluded) {
    require(
        c >= 0 && static_cast<std::size_t>(c) < classes, where,
        "excluded class " + std::to_string(c) + " is outside [0, " + std::to_string(classes) + ")");
    mask[static_cast<std::size_t>(c)] = 1;
  }
  return mask;
}

inline semseg_scores empty_scores(std::size_t classes) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  semseg_scores s;
  s.iou.assign(classes, nan);
  s.recall.assign(classes, nan);
  s.counted.assign(classes, 0);
  return s;
}

/// ConceptGraphs: the matrix restricted to the kept classes' rows and columns (unpredicted
/// points stay in their row: a miss), IoU = C_cc / max(1, row + col - C_cc), recall = C_cc /
/// max(1, row), fmIoU = sum IoU_c row_c / sum(C).
inline semseg_scores conceptgraphs_scores(const confusion_matrix& m,
                                          const std::vector<std::uint8_t>& kept) {
  const std::size_t k = m.classes();
  semseg_scores s = empty_scores(k);
  std::vector<std::uint64_t> row(k, 0), col(k, 0);
  std::uint64_t total = 0;
  for (std::size_t i = 0; i < k; ++i) {
    if (!kept[i]) continue;
    for (std::size_t j = 0; j < k; ++j) {
      if (!kept[j]) continue;
      row[i] += m(i, static_cast<std::int32_t>(j));
      col[j] += m(i, static_cast<std::int32_t>(j));
    }
    row[i] += m(i, unlabelled);
    total += row[i];
  }
  double sum_iou = 0, sum_recall = 0, weighted = 0;
  for (std::size_t c = 0; c < k; ++c) {
    if (!kept[c]) continue;
    const auto tp = static_cast<double>(m(c, static_cast<std::int32_t>(c)));
    const double union_ = static_cast<double>(row[c] + col[c]) - tp;
    s.iou[c] = tp / (union_ > 1 ? union_ : 1);
    s.recall[c] = tp / (row[c] > 1 ? static_cast<double>(row[c]) : 1);
    s.counted[c] = 1;
    ++s.classes_counted;
    sum_iou += s.iou[c];
    sum_recall += s.recall[c];
    weighted += s.iou[c] * static_cast<double>(row[c]);
  }
  s.points = total;
  if (s.classes_counted == 0) return s;
  const auto n = static_cast<double>(s.classes_counted);
  s.miou = sum_iou / n;
  s.macc = sum_recall / n;
  s.fmiou = weighted / (total > 1 ? static_cast<double>(total) : 1);
  return s;
}

/// HOV-SG: full rows and columns (ignored-GT points still count in their predicted column);
/// classes counted = non-ignored classes with ground-truth points.
inline semseg_scores hovsg_scores(const confusion_matrix& m,
                                  const std::vector<std::uint8_t>& ignored) {
  const std::size_t k = m.classes();
  semseg_scores s = empty_scores(k);
  double sum_iou = 0, sum_recall = 0, weighted = 0;
  std::uint64_t kept_points = 0;
  for (std::size_t c = 0; c < k; ++c) {
    if (ignored[c]) continue;
    const std::uint64_t t = m.row_sum(c), p = m.column_sum(c);
    const std::uint64_t tp = m(c, static_cast<std::int32_t>(c));
    if (t + p == 0) continue;  // in neither prediction nor ground truth: no value
    s.iou[c] = static_cast<double>(tp) / static_cast<double>(t + p - tp);
    sum_iou += s.iou[c];
    if (t == 0) continue;  // predicted only: its IoU of 0 adds nothing, no recall
    s.recall[c] = static_cast<double>(tp) / static_cast<double>(t);
    s.counted[c] = 1;
    ++s.classes_counted;
    sum_recall += s.recall[c];
    weighted += s.iou[c] * static_cast<double>(t);
    kept_points += t;
  }
  s.points = kept_points;
  if (s.classes_counted == 0) return s;
  const auto n = static_cast<double>(s.classes_counted);
  s.miou = sum_iou / n;
  s.macc = sum_recall / n;
  s.fmiou = weighted / static_cast<double>(kept_points);
  return s;
}

}  // namespace detail

/// One scene's figures under `options`. ConceptGraphs keeps the classes that are present in the
/// scene's ground truth (`m.present`) and not excluded; HOV-SG counts the non-ignored classes
/// with ground-truth points. Throws `disc::error` ("disc::eval::semseg_scores_of: ...") for an
/// excluded class outside [0, classes).
inline semseg_scores semseg_scores_of(const confusion_matrix& m,
                                      const semseg_options& options = {}) {
  constexpr const char* where = "disc::eval::semseg_scores_of";
  const auto excluded = detail::excluded_mask(options, m.classes(), where);
  if (options.kind == protocol::hovsg) return detail::hovsg_scores(m, excluded);
  std::vector<std::uint8_t> kept(m.classes(), 0);
  for (std::size_t c = 0; c < m.classes(); ++c)
    kept[c] = static_cast<std::uint8_t>(!excluded[c] && m.present(c));
  return detail::conceptgraphs_scores(m, kept);
}

/// Per-scene figures and the all-scenes figure of `scenes` (one matrix each, all of the same
/// class count). ConceptGraphs: "all" sums the matrices and keeps the non-excluded classes
/// with ground-truth points in the sum. HOV-SG: "all" averages each mean over the scenes where
/// it is defined, and each class's iou and recall over the scenes where the class has a value.
/// Throws `disc::error` ("disc::eval::evaluate_semseg: ...") for matrices of different class
/// counts or an excluded class out of range. No scenes give NaN figures.
inline semseg_report evaluate_semseg(std::span<const confusion_matrix> scenes,
                                     const semseg_options& options = {}) {
  constexpr const char* where = "disc::eval::evaluate_semseg";
  const std::size_t k = scenes.empty() ? 0 : scenes[0].classes();
  semseg_report r;
  for (const auto& m : scenes) {
    require(
        m.classes() == k, where,
        "scenes have " + std::to_string(k) + " and " + std::to_string(m.classes()) + " classes");
    r.scenes.push_back(semseg_scores_of(m, options));
  }
  const auto excluded = detail::excluded_mask(options, k, where);
  if (options.kind == protocol::conceptgraphs) {
    confusion_matrix sum(k);
    for (const auto& m : scenes)
      sum += m;
    std::vector<std::uint8_t> kept(k, 0);
    for (std::size_t c = 0; c < k; ++c)
      kept[c] = static_cast<std::uint8_t>(!excluded[c] && sum.row_sum(c) > 0);
    r.all = detail::conceptgraphs_scores(sum, kept);
    return r;
  }
  r.all = detail::empty_scores(k);
  r.all.macc = r.all.miou = r.all.fmiou = 0;
  std::size_t defined = 0;
  for (const auto& s : r.scenes) {
    if (s.classes_counted == 0) continue;
    ++defined;
    r.all.macc += s.macc;
    r.all.miou += s.miou;
    r.all.fmiou += s.fmiou;
    r.all.points += s.points;
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double d = static_cast<double>(defined);
  r.all.macc = defined ? r.all.macc / d : nan;
  r.all.miou = defined ? r.all.miou / d : nan;
  r.all.fmiou = defined ? r.all.fmiou / d : nan;
  for (std::size_t c = 0; c < k; ++c) {
    double iou = 0, recall = 0;
    std::size_t n_iou = 0, n_recall = 0;
    for (const auto& s : r.scenes) {
      if (!std::isnan(s.iou[c])) iou += s.iou[c], ++n_iou;
      if (!std::isnan(s.recall[c])) recall += s.recall[c], ++n_recall;
      if (s.counted[c]) r.all.counted[c] = 1;
    }
    if (n_iou) r.all.iou[c] = iou / static_cast<double>(n_iou);
    if (n_recall) r.all.recall[c] = recall / static_cast<double>(n_recall);
    r.all.classes_counted += r.all.counted[c];
  }
  return r;
}

/// The class ids ConceptGraphs excludes on Replica: the names "other", "floor", "wall",
/// "ceiling", "door", "window" (compared exactly, ignoring case and surrounding blanks).
inline std::vector<std::int32_t> conceptgraphs_excluded(std::span<const std::string> names) {
  return detail::classes_named(names, {"other", "floor", "wall", "ceiling", "door", "window"},
                               false);
}

/// The class ids HOV-SG ignores on Replica: names containing "wall", "floor", "ceiling",
/// "door", "window" or "background" (ignoring case).
inline std::vector<std::int32_t> hovsg_ignored(std::span<const std::string> names) {
  return detail::classes_named(names, {"wall", "floor", "ceiling", "door", "window", "background"},
                               true);
}

/// The ScanNet ids HOV-SG ignores: 0, 1, 7, 8, 20 (wall, floor, door, window, background).
inline std::vector<std::int32_t> hovsg_scannet_ignored() {
  return {0, 1, 7, 8, 20};
}

}  // namespace disc::eval

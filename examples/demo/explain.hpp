// disc_demo --explain: why covered objects went unmatched. For every ground-truth object with
// coverage >= 0.5 that the object matching left out, and every object instance that matched
// nothing, the instances or objects it overlaps most, with sizes, shared voxels, IoU and labels:
// a merge into a neighbour, a split, or a structural label shows at a glance.
#pragma once

#include "quality.hpp"

#include <disc/sim/classes.hpp>
#include <disc/sim/scene_types.hpp>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <iterator>
#include <string>
#include <vector>

namespace disc_demo {

namespace detail {

inline std::string class_text(std::int32_t c) {
  return c < 0 ? std::string("(none)") : std::string(disc::sim::class_name(std::uint32_t(c)));
}

/// The `top` pairs of `pairs` with the largest shared count, in that order.
inline std::vector<overlap> largest(std::vector<overlap> pairs, std::size_t top) {
  std::sort(pairs.begin(), pairs.end(),
            [](const overlap& a, const overlap& b) { return a.shared > b.shared; });
  if (pairs.size() > top) pairs.resize(top);
  return pairs;
}

}  // namespace detail

/// Why a covered object went unmatched, judged from the instance sharing most of its voxels.
enum class miss_cause {
  found_unmatched,
  nothing,
  partial,
  absorbed_structure,
  absorbed_object,
  split
};
inline constexpr const char* miss_cause_names[] = {
    "found (IoU >= 0.5) but not an object match", "nothing predicted (< 10 % in any instance)",
    "partial (a pure instance, too small)",       "absorbed by a structural instance",
    "absorbed by another object's instance",      "split (no instance holds half)"};

/// `best` shares the most voxels with the object (`gt` voxels); `best_size` is its size.
inline miss_cause classify_miss(const overlap& best, std::size_t best_size, std::uint64_t gt,
                                bool best_is_object) {
  const double shared = double(best.shared);
  if (shared / (double(best_size) + double(gt) - shared) >= 0.5) return miss_cause::found_unmatched;
  if (shared < 0.1 * double(gt)) return miss_cause::nothing;
  if (shared >= 0.8 * double(best_size)) return miss_cause::partial;
  if (shared >= 0.5 * double(gt))
    return best_is_object ? miss_cause::absorbed_object : miss_cause::absorbed_structure;
  return miss_cause::split;
}

/// Counts of each miss_cause, printed as one table.
struct miss_tally {
  std::size_t count[std::size(miss_cause_names)] = {};
  void add(miss_cause c) { ++count[static_cast<std::size_t>(c)]; }
  void print() const {
    std::printf("explain: missed covered objects by cause\n");
    for (std::size_t i = 0; i < std::size(miss_cause_names); ++i)
      std::printf("  %-48s %zu\n", miss_cause_names[i], count[i]);
  }
};

/// Prints the unmatched covered objects and the unmatched object instances of one matching
/// (`m`, made with the object selections of `sel` from `pairs`).
inline void explain_matching(const disc::sim::scene& s, const predicted_instances& pred,
                             const std::vector<overlap>& pairs,
                             const std::vector<std::uint64_t>& gt_voxels,
                             const std::vector<double>& coverage,
                             const std::vector<std::int32_t>& label_any, const selections& sel,
                             const match_scores& m) {
  std::vector<std::vector<overlap>> by_gt(gt_voxels.size()), by_pred(pred.ids.size());
  for (const overlap& o : pairs) {
    by_gt[o.gt].push_back(o);
    by_pred[o.pred].push_back(o);
  }
  std::vector<std::uint8_t> pred_matched(pred.ids.size(), 0);
  for (std::int32_t p : m.gt_match)
    if (p >= 0) pred_matched[static_cast<std::size_t>(p)] = 1;
  auto iou = [&](const overlap& o) {
    return double(o.shared)
           / (double(pred.voxels[o.pred].size()) + double(gt_voxels[o.gt]) - double(o.shared));
  };
  std::printf(
      "explain: covered objects without a match (id class voxels coverage | best "
      "instances: id voxels shared IoU label object?)\n");
  miss_tally tally;
  for (std::size_t g = 0; g < gt_voxels.size(); ++g) {
    if (!sel.gt_obj[g] || coverage[g] < 0.5 || m.gt_match[g] >= 0) continue;
    const auto best = detail::largest(by_gt[g], 1);
    if (best.empty())
      tally.add(miss_cause::nothing);
    else
      tally.add(classify_miss(best[0], pred.voxels[best[0].pred].size(), gt_voxels[g],
                              sel.pred_obj[best[0].pred] != 0));
    std::printf("  gt %zu %s %llu %.2f |", g,
                detail::class_text(std::int32_t(s.class_of(std::uint32_t(g)))).c_str(),
                static_cast<unsigned long long>(gt_voxels[g]), coverage[g]);
    for (const overlap& o : detail::largest(by_gt[g], 3))
      std::printf(" [%u %zu %llu %.2f %s%s]", pred.ids[o.pred], pred.voxels[o.pred].size(),
                  static_cast<unsigned long long>(o.shared), iou(o),
                  detail::class_text(label_any[o.pred]).c_str(),
                  sel.pred_obj[o.pred] ? "" : " !obj");
    std::printf("\n");
  }
  std::printf(
      "explain: object instances without a match (id voxels label | best objects: id "
      "class voxels shared IoU)\n");
  for (std::size_t p = 0; p < pred.ids.size(); ++p) {
    if (!sel.pred_obj[p] || pred_matched[p]) continue;
    std::printf("  instance %u %zu %s |", pred.ids[p], pred.voxels[p].size(),
                detail::class_text(label_any[p]).c_str());
    for (const overlap& o : detail::largest(by_pred[p], 3))
      std::printf(" [%u %s %llu %llu %.2f]", o.gt,
                  detail::class_text(std::int32_t(s.class_of(o.gt))).c_str(),
                  static_cast<unsigned long long>(gt_voxels[o.gt]),
                  static_cast<unsigned long long>(o.shared), iou(o));
    std::printf("\n");
  }
  tally.print();
}

}  // namespace disc_demo

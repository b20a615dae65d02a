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
  for (std::size_t g = 0; g < gt_voxels.size(); ++g) {
    if (!sel.gt_obj[g] || coverage[g] < 0.5 || m.gt_match[g] >= 0) continue;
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
}

}  // namespace disc_demo

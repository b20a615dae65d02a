// disc_demo's quality figures against the ground truth: instance precision and recall from a
// Hungarian matching on voxel IoU, and semantic mAcc / mIoU / fmIoU (ConceptGraphs protocol) from
// the instances' labels.
#pragma once

#include "truth.hpp"

#include <disc/eval.hpp>
#include <disc/map/instance_map.hpp>
#include <disc/sim/classes.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <vector>

namespace disc_demo {

/// The alive instances of a map, on the host.
struct predicted_instances {
  std::vector<std::uint32_t> ids;                    ///< alive ids, ascending
  std::vector<std::vector<disc::voxel_key>> voxels;  ///< per entry of ids: sorted voxels
};

template <class P, class M>
predicted_instances predicted_of(const P& policy, const disc::instance_map<M>& map) {
  const auto rec = disc::to_host(policy, map.records());
  const auto heap = disc::to_host(policy, map.heap());
  predicted_instances out;
  for (std::uint32_t i = 0; i < rec.size(); ++i) {
    if (!rec[i].alive) continue;
    out.ids.push_back(i);
    const auto first = heap.begin() + rec[i].voxel_begin;
    out.voxels.emplace_back(first, first + rec[i].voxel_count);
  }
  return out;
}

/// Shared voxels of a predicted instance (entry p) with a ground-truth instance.
struct overlap {
  std::uint32_t pred, gt;
  std::uint64_t shared;
};

/// Every (predicted, ground-truth) pair sharing at least one voxel.
inline std::vector<overlap> overlaps(const predicted_instances& pred, const voxel_coder& coder,
                                     const std::vector<std::uint64_t>& codes) {
  std::vector<overlap> out;
  std::vector<std::uint32_t> owners;
  for (std::uint32_t p = 0; p < pred.ids.size(); ++p) {
    owners.clear();
    for (disc::voxel_key k : pred.voxels[p]) {
      const std::uint64_t v = coder.index(k);
      if (v == voxel_coder::invalid) continue;
      auto it = std::lower_bound(codes.begin(), codes.end(), coder.code(v, 0));
      for (; it != codes.end() && *it / coder.radix == v; ++it)
        owners.push_back(static_cast<std::uint32_t>(*it % coder.radix));
    }
    std::sort(owners.begin(), owners.end());
    for (std::size_t a = 0; a < owners.size();) {
      std::size_t b = a;
      while (b < owners.size() && owners[b] == owners[a])
        ++b;
      out.push_back({p, owners[a], b - a});
      a = b;
    }
  }
  return out;
}

/// Which predicted entries and ground-truth ids take part in each matching.
struct selections {
  std::vector<std::uint8_t> pred_obj, pred_all, gt_obj, gt_all;
};

inline selections select(const disc::sim::scene& s, std::size_t radix,
                         const std::vector<std::int32_t>& label_any) {
  selections sel{std::vector<std::uint8_t>(label_any.size()),
                 std::vector<std::uint8_t>(label_any.size(), 1),
                 std::vector<std::uint8_t>(radix, 0), std::vector<std::uint8_t>(radix, 0)};
  // Objects (ScanNet's instance protocol): ground truth = the placed objects; predictions = the
  // instances whose own label is not a structural class.
  for (std::size_t p = 0; p < label_any.size(); ++p)
    sel.pred_obj[p] = label_any[p] >= 0 && !disc::sim::is_structural(std::uint32_t(label_any[p]));
  for (const auto& inst : s.instances) {
    sel.gt_obj[inst.id] = !disc::sim::is_structural(inst.class_id);
    sel.gt_all[inst.id] = inst.primitive_count > 0;  // doors are openings, never rendered
  }
  return sel;
}

/// Instance matching figures over a selection of predicted and ground-truth instances.
struct match_scores {
  std::size_t predicted = 0, gt = 0, gt_covered = 0;  ///< selected; covered: coverage >= 0.5
  std::size_t matches = 0, matches_covered = 0;
  double mean_iou = NAN;               ///< over the matches
  std::vector<std::int32_t> gt_match;  ///< per ground-truth id: the matched predicted entry or -1
  [[nodiscard]] double precision() const { return predicted ? double(matches) / predicted : NAN; }
  [[nodiscard]] double recall() const {
    return gt_covered ? double(matches_covered) / gt_covered : NAN;
  }
  [[nodiscard]] double recall_all() const { return gt ? double(matches) / gt : NAN; }
};

namespace detail {

inline std::uint32_t find_root(std::vector<std::uint32_t>& parent, std::uint32_t x) {
  while (parent[x] != x)
    x = parent[x] = parent[parent[x]];
  return x;
}

}  // namespace detail

/// Hungarian matching (maximum total IoU among pairs with IoU >= min_iou) of the predicted
/// entries with use_pred[p] and the ground-truth ids with use_gt[id]. The bipartite graph of
/// admissible pairs is split into connected components, each solved exactly on its own: the
/// optimum over the whole graph is the union of the components' optima.
inline match_scores match_instances(const predicted_instances& pred,
                                    const std::vector<overlap>& pairs,
                                    const std::vector<std::uint64_t>& gt_voxels,
                                    const std::vector<double>& coverage,
                                    const std::vector<std::uint8_t>& use_pred,
                                    const std::vector<std::uint8_t>& use_gt, double min_iou = 0.5) {
  match_scores s;
  const std::size_t np = pred.ids.size(), ng = use_gt.size();
  s.gt_match.assign(ng, -1);
  for (std::size_t p = 0; p < np; ++p)
    s.predicted += use_pred[p];
  for (std::size_t g = 0; g < ng; ++g) {
    s.gt += use_gt[g];
    s.gt_covered += use_gt[g] && coverage[g] >= 0.5;
  }
  struct edge {
    std::uint32_t p, g;
    double iou;
  };
  std::vector<edge> edges;
  for (const overlap& o : pairs) {
    if (!use_pred[o.pred] || !use_gt[o.gt]) continue;
    const double uni = double(pred.voxels[o.pred].size()) + double(gt_voxels[o.gt]) - o.shared;
    const double iou = uni > 0 ? double(o.shared) / uni : 0.0;
    if (iou >= min_iou) edges.push_back({o.pred, o.gt, iou});
  }
  std::vector<std::uint32_t> parent(np + ng);
  std::iota(parent.begin(), parent.end(), 0u);
  for (const edge& e : edges)
    parent[detail::find_root(parent, e.p)] =
        detail::find_root(parent, static_cast<std::uint32_t>(np + e.g));
  std::vector<std::vector<edge>> comp(np + ng);
  for (const edge& e : edges)
    comp[detail::find_root(parent, e.p)].push_back(e);
  double iou_sum = 0;
  for (const auto& c : comp) {
    if (c.empty()) continue;
    std::vector<std::uint32_t> rows, cols;
    for (const edge& e : c)
      rows.push_back(e.p), cols.push_back(e.g);
    std::sort(rows.begin(), rows.end());
    rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
    std::sort(cols.begin(), cols.end());
    cols.erase(std::unique(cols.begin(), cols.end()), cols.end());
    std::vector<double> w(rows.size() * cols.size(), -INFINITY);
    for (const edge& e : c) {
      const auto r = std::lower_bound(rows.begin(), rows.end(), e.p) - rows.begin();
      const auto k = std::lower_bound(cols.begin(), cols.end(), e.g) - cols.begin();
      w[static_cast<std::size_t>(r) * cols.size() + static_cast<std::size_t>(k)] = e.iou;
    }
    const auto a = disc::eval::max_weight_assignment(w, rows.size(), cols.size());
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const std::int32_t k = a.row_to_col[r];
      if (k < 0) continue;
      const double iou = w[r * cols.size() + static_cast<std::size_t>(k)];
      if (!(iou >= min_iou)) continue;
      ++s.matches;
      s.matches_covered += coverage[cols[static_cast<std::size_t>(k)]] >= 0.5;
      s.gt_match[cols[static_cast<std::size_t>(k)]] = static_cast<std::int32_t>(rows[r]);
      iou_sum += iou;
    }
  }
  if (s.matches) s.mean_iou = iou_sum / double(s.matches);
  return s;
}

/// The semantic confusion of the map's voxels (ConceptGraphs: each predicted voxel centre takes
/// the class of the nearest observed ground-truth voxel centre) with every predicted instance's
/// label (`labels[p]` per entry of pred.ids, -1 = none).
template <class P>
disc::eval::confusion_matrix semantic_confusion(const P& policy, const disc::sim::scene& s,
                                                const voxel_coder& coder,
                                                const std::vector<std::uint64_t>& codes,
                                                const predicted_instances& pred,
                                                const std::vector<std::int32_t>& labels) {
  std::vector<disc::vec3f> gt_points(codes.size()), pred_points;
  std::vector<std::int32_t> gt_labels(codes.size()), pred_labels;
  for (std::size_t i = 0; i < codes.size(); ++i) {
    gt_points[i] = coder.centre(codes[i] / coder.radix);
    gt_labels[i] =
        static_cast<std::int32_t>(s.class_of(static_cast<std::uint32_t>(codes[i] % coder.radix)));
  }
  for (std::size_t p = 0; p < pred.ids.size(); ++p)
    for (disc::voxel_key k : pred.voxels[p]) {
      pred_points.push_back(k.centre(coder.voxel_size));
      pred_labels.push_back(labels[p]);
    }
  return disc::eval::point_cloud_confusion(
      policy, disc::to_buffer(policy, gt_points), disc::to_buffer(policy, gt_labels),
      disc::to_buffer(policy, pred_points), disc::to_buffer(policy, pred_labels),
      disc::sim::class_count);
}

/// Class "none" and the structural classes (wall, floor, ceiling, stairs, door): the classes
/// ConceptGraphs leaves out of its Replica figures (plus stairs, which Replica does not have).
inline std::vector<std::int32_t> structural_classes() {
  std::vector<std::int32_t> out{0};
  for (std::uint32_t c = 1; c < disc::sim::class_count; ++c)
    if (disc::sim::is_structural(c)) out.push_back(static_cast<std::int32_t>(c));
  return out;
}

}  // namespace disc_demo

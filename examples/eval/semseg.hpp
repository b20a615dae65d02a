// disc_eval semseg: mAcc, mIoU and fmIoU of a labelled prediction (a PLY, or a saved map whose
// instances are labelled by their CLIP feature) against a labelled ground-truth cloud.
#pragma once

#include <disc/eval.hpp>

#include "common/json.hpp"
#include "eval/inputs.hpp"
#include "eval/options.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace disc_eval {

namespace ev = disc::eval;

/// The class ids of the --exclude names, or the protocol's default list.
inline std::vector<std::int32_t> excluded_classes(const options& o,
                                                  const std::vector<std::string>& names,
                                                  ev::protocol kind) {
  if (!o.exclude)
    return kind == ev::protocol::hovsg ? ev::hovsg_ignored(names)
                                       : ev::conceptgraphs_excluded(names);
  std::vector<std::int32_t> out;
  for (const std::string& e : *o.exclude) {
    std::size_t c = 0;
    while (c < names.size() && names[c] != e)
      ++c;
    if (c == names.size()) bad_input("--exclude", "'" + e + "' is not a class of " + o.classes);
    out.push_back(static_cast<std::int32_t>(c));
  }
  return out;
}

/// Per predicted point, its instance's class by cosine with the class texts. ConceptGraphs
/// sets the logits of excluded classes and of classes absent from the ground truth to -inf
/// first; HOV-SG takes the argmax over all classes.
inline std::vector<std::int32_t> map_point_labels(const predicted_objects& objects,
                                                  const feature_rows& text,
                                                  const std::vector<std::int32_t>& gt_labels,
                                                  const std::vector<std::int32_t>& excluded,
                                                  ev::protocol kind) {
  std::vector<std::uint8_t> allowed(text.rows, 1);
  if (kind == ev::protocol::conceptgraphs) {
    std::vector<std::uint8_t> present(text.rows, 0);
    for (std::int32_t l : gt_labels)
      if (l >= 0) present[static_cast<std::size_t>(l)] = 1;
    allowed = present;
    for (std::int32_t c : excluded)
      allowed[static_cast<std::size_t>(c)] = 0;
  }
  const auto per_object =
      ev::classify_by_cosine(objects.features.values, text.values, text.dims, allowed);
  std::vector<std::int32_t> out(objects.instance.size());
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = per_object[static_cast<std::size_t>(objects.instance[i])];
  return out;
}

/// The figures as JSON: the means, then per-class iou and recall by class name (null where
/// the protocol gives no value), and which classes the means count.
inline std::string semseg_json(const options& o, const std::vector<std::string>& names,
                               ev::protocol kind, const std::vector<std::int32_t>& excluded,
                               const ev::semseg_scores& s, std::size_t pred_points) {
  disc_examples::json_writer j;
  j.begin_object().member("command", "semseg").member("protocol", ev::to_string(kind));
  j.member("source", o.map.empty() ? "pred" : "map").member("classes", names.size());
  j.key("excluded").begin_array();
  for (std::int32_t c : excluded)
    j.value(names[static_cast<std::size_t>(c)]);
  j.end_array();
  j.member("pred_points", pred_points).member("points", s.points);
  j.member("classes_counted", s.classes_counted);
  j.member("mAcc", s.macc).member("mIoU", s.miou).member("fmIoU", s.fmiou);
  const auto per_class = [&](const char* key, const std::vector<double>& v) {
    j.key(key).begin_object();
    for (std::size_t c = 0; c < names.size(); ++c)
      j.member(names[c], v[c]);
    j.end_object();
  };
  per_class("iou", s.iou);
  per_class("recall", s.recall);
  j.key("counted").begin_array();
  for (std::size_t c = 0; c < names.size(); ++c)
    if (s.counted[c]) j.value(names[c]);
  j.end_array().end_object();
  return j.str();
}

/// Runs the semseg command; returns the JSON report.
inline std::string run_semseg(const options& o) {
  const disc::host policy;
  const auto names = read_classes(o.classes);
  const auto k = static_cast<std::int32_t>(names.size());
  const std::string note = " (" + o.classes + " lists " + std::to_string(k) + " classes)";
  const auto kind = o.protocol == "hovsg" ? ev::protocol::hovsg : ev::protocol::conceptgraphs;
  const auto excluded = excluded_classes(o, names, kind);
  const auto gt = read_cloud(o.gt);
  const auto gt_labels = int_column(gt, o.gt, "label", -1, k, note);
  std::vector<vec3f> pred_points;
  std::vector<std::int32_t> pred_labels;
  if (o.map.empty()) {
    const auto pred = read_cloud(o.pred);
    pred_labels = int_column(pred, o.pred, "label", -1, k, note);
    pred_points = pred.points;
  } else {
    const auto objects = map_objects(o.map);
    const auto text = read_text_features(o.text_features, names.size(), objects.features.dims);
    pred_labels = map_point_labels(objects, text, gt_labels, excluded, kind);
    pred_points = objects.points;
  }
  const std::size_t pred_count = pred_points.size();
  if (!o.reconstruction.empty()) {
    // Each reconstruction point takes the label of its nearest predicted point.
    auto rec = read_cloud(o.reconstruction);
    const auto nb = ev::find_nearest(policy, rec.points, pred_points, 1);
    pred_labels = disc::to_host(policy, ev::neighbour_labels(policy, nb, pred_labels));
    pred_points = std::move(rec.points);
  }
  const auto m = ev::point_cloud_confusion(policy, gt.points, gt_labels, pred_points, pred_labels,
                                           names.size(), kind);
  const auto s = ev::semseg_scores_of(m, {kind, excluded});
  return semseg_json(o, names, kind, excluded, s, pred_count);
}

}  // namespace disc_eval

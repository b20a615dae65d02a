// disc_eval retrieval: HOV-SG's object retrieval (Hungarian matching on point overlaps, then the
// rank of each matched ground-truth class by cosine with the predicted feature) of predicted
// objects (a PLY with an instance column and a feature per instance, or a saved map) against a
// ground-truth cloud with instance and label columns.
#pragma once

#include <disc/eval.hpp>

#include "common/json.hpp"
#include "eval/inputs.hpp"
#include "eval/options.hpp"

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace disc_eval {

namespace ev = disc::eval;

/// Points grouped by object (CSR): object o holds points [offsets[o], offsets[o + 1]).
struct grouped_points {
  std::vector<vec3f> points;
  std::vector<std::size_t> offsets;
};

/// Groups `points` by `object` (in [0, objects), or -1: in none, left out).
inline grouped_points group_by_object(const std::vector<vec3f>& points,
                                      const std::vector<std::int32_t>& object,
                                      std::size_t objects) {
  grouped_points g{{}, std::vector<std::size_t>(objects + 1, 0)};
  for (std::int32_t o : object)
    if (o >= 0) ++g.offsets[static_cast<std::size_t>(o) + 1];
  for (std::size_t o = 0; o < objects; ++o)
    g.offsets[o + 1] += g.offsets[o];
  g.points.resize(g.offsets.back());
  std::vector<std::size_t> fill(g.offsets.begin(), g.offsets.end() - 1);
  for (std::size_t i = 0; i < points.size(); ++i)
    if (object[i] >= 0) g.points[fill[static_cast<std::size_t>(object[i])]++] = points[i];
  return g;
}

/// The ground-truth objects: distinct instance ids >= 0 in ascending order, each with one
/// class (the label of all its points).
struct gt_objects {
  std::vector<std::int32_t> ids, classes, dense;  ///< dense: per point, the object or -1
};

inline gt_objects gt_objects_of(const std::string& file, const std::vector<std::int32_t>& instance,
                                const std::vector<std::int32_t>& label) {
  std::map<std::int32_t, std::int32_t> cls;  // instance id -> class
  for (std::size_t i = 0; i < instance.size(); ++i) {
    if (instance[i] < 0) continue;
    if (label[i] < 0)
      bad_input(file, "point " + std::to_string(i) + " of instance " + std::to_string(instance[i])
                          + " has no label");
    const auto [it, fresh] = cls.emplace(instance[i], label[i]);
    if (!fresh && it->second != label[i])
      bad_input(file, "instance " + std::to_string(instance[i]) + " has labels "
                          + std::to_string(it->second) + " and " + std::to_string(label[i]));
  }
  gt_objects g;
  std::map<std::int32_t, std::int32_t> dense;
  for (const auto& [id, c] : cls) {
    dense[id] = static_cast<std::int32_t>(g.ids.size());
    g.ids.push_back(id);
    g.classes.push_back(c);
  }
  for (std::int32_t id : instance)
    g.dense.push_back(id < 0 ? -1 : dense[id]);
  return g;
}

/// The predicted objects of --pred and --pred-features: instance i of the PLY is row i.
inline predicted_objects pred_objects(const options& o) {
  predicted_objects p;
  p.features = read_features(o.pred_features);
  const auto cloud = read_cloud(o.pred);
  const std::string note =
      " (" + o.pred_features + " holds " + std::to_string(p.features.rows) + " instance features)";
  p.instance =
      int_column(cloud, o.pred, "instance", -1, static_cast<std::int32_t>(p.features.rows), note);
  p.points = cloud.points;
  for (std::size_t i = 0; i < p.features.rows; ++i)
    p.ids.push_back(static_cast<std::uint32_t>(i));
  return p;
}

inline std::string retrieval_json(const options& o, const predicted_objects& pred,
                                  const gt_objects& gt, const ev::retrieval_result& r) {
  disc_examples::json_writer j;
  j.begin_object().member("command", "retrieval").member("source", o.map.empty() ? "pred" : "map");
  j.member("classes", r.scores.classes).member("radius", o.radius);
  j.member("pred_objects", pred.ids.size()).member("gt_objects", gt.ids.size());
  j.member("pairs", r.pairs.size());
  j.key("acc_at_k").begin_object();
  for (std::size_t i = 0; i < r.scores.ks.size(); ++i)
    j.member(std::to_string(r.scores.ks[i]), r.scores.accuracy[i]);
  j.end_object().member("auc_top_k", r.scores.auc);
  j.key("matches").begin_array();
  for (const auto& p : r.pairs) {
    j.begin_object().member("pred", pred.ids[p.pred]).member("gt", gt.ids[p.gt]);
    j.member("gt_class", gt.classes[p.gt]).member("overlap", p.overlap).member("rank", p.rank);
    j.end_object();
  }
  j.end_array().end_object();
  return j.str();
}

/// Runs the retrieval command; returns the JSON report.
inline std::string run_retrieval(const options& o) {
  const auto names = read_classes(o.classes);
  const auto k = static_cast<std::int32_t>(names.size());
  const auto pred = o.map.empty() ? pred_objects(o) : map_objects(o.map);
  const auto text = read_text_features(o.text_features, names.size(), pred.features.dims);
  const auto gt_cloud = read_cloud(o.gt);
  const auto gt_instance = int_column(gt_cloud, o.gt, "instance", -1, INT32_MAX, "");
  const auto gt_label = int_column(gt_cloud, o.gt, "label", -1, k,
                                   " (" + o.classes + " lists " + std::to_string(k) + " classes)");
  const auto gt = gt_objects_of(o.gt, gt_instance, gt_label);
  const auto pg = group_by_object(pred.points, pred.instance, pred.ids.size());
  const auto gg = group_by_object(gt_cloud.points, gt.dense, gt.ids.size());
  const auto overlaps =
      ev::object_overlaps(disc::host{}, pg.points, pg.offsets, gg.points, gg.offsets, o.radius);
  const auto r =
      ev::evaluate_retrieval(overlaps, pred.ids.size(), gt.ids.size(), pred.features.values,
                             text.values, text.dims, gt.classes, o.ks);
  return retrieval_json(o, pred, gt, r);
}

}  // namespace disc_eval

// Open-vocabulary and spatial queries on an instance map: text embeddings to ranked instances,
// per-class labels with excluded classes, per-voxel scores for heat maps, the instances at
// points and the instances in a box. Merged and dropped instances never appear.
#pragma once

#include <disc/features/ranking.hpp>
#include <disc/map/instance_map.hpp>
#include <disc/map/voxel_index.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

namespace disc {

/// The k best instances per text query: ids[t * k + r], scores[t * k + r] for rank r (no_index
/// and -inf past the alive instances).
template <memory_space M>
struct instance_ranking {
  buffer<std::uint32_t, M> ids;
  buffer<float, M> scores;
  std::size_t queries = 0, k = 0;
};

namespace detail {

/// Cosines of every id's CLIP feature with every text row (N x T), -inf for ids not alive.
template <class P, class M>
buffer<float, M> alive_scores(const P& policy, const instance_map<M>& map, view<const float> text,
                              const char* where) {
  const std::uint32_t c = map.clip().channels();
  require(text.size() % c == 0, where,
          "text has " + std::to_string(text.size()) + " values, not a multiple of the "
              + std::to_string(c) + " CLIP channels");
  const std::size_t n = map.size(), t = text.size() / c;
  buffer<float, M> scores(policy, n * t);
  if (n * t == 0) return scores;
  cosine_scores(policy, map.clip(), text, scores);
  auto rec = map.records();
  auto sv = scores.view();
  for_each_index(policy, n * t, [=] DISC_HD(std::size_t i) {
    if (!rec[i / t].alive) sv[i] = -std::numeric_limits<float>::infinity();
  });
  return scores;
}

}  // namespace detail

/// Ranks the alive instances for each of the T text embeddings (`text`: T x C, row-major) by
/// cosine with their CLIP feature. Throws disc::error for k == 0 or a text size that is not a
/// multiple of the CLIP channels.
template <execution_policy P, class M = memory_space_t<P>>
instance_ranking<M> rank_instances(const P& policy, const instance_map<M>& map,
                                   view<const float> text, std::size_t k) {
  constexpr const char* where = "disc::rank_instances";
  require(k > 0, where, "k must be > 0");
  const auto scores = detail::alive_scores(policy, map, text, where);
  const std::size_t t = text.size() / map.clip().channels();
  instance_ranking<M> r{buffer<std::uint32_t, M>(policy, t * k), buffer<float, M>(policy, t * k), t,
                        k};
  if (map.size() == 0) {
    fill(policy, r.ids, no_index);
    fill(policy, r.scores, -std::numeric_limits<float>::infinity());
    return r;
  }
  top_k(policy, scores, map.size(), t, k, r.ids, r.scores);
  return r;
}

/// Per id: the best class among the T text embeddings whose `excluded` flag is 0 (empty: none
/// excluded) and its cosine; no_index and -inf for ids not alive.
template <execution_policy P, class M = memory_space_t<P>>
std::pair<buffer<std::uint32_t, M>, buffer<float, M>> label_instances(
    const P& policy, const instance_map<M>& map, view<const float> text,
    view<const std::uint8_t> excluded = {}) {
  constexpr const char* where = "disc::label_instances";
  const auto scores = detail::alive_scores(policy, map, text, where);
  const std::size_t t = text.size() / map.clip().channels();
  buffer<std::uint32_t, M> best(policy, map.size());
  buffer<float, M> score(policy, map.size());
  best_class(policy, scores, map.size(), t, excluded, best, score);
  auto rec = map.records();
  auto bv = best.view();
  for_each_index(policy, map.size(), [=] DISC_HD(std::size_t i) {
    if (!rec[i].alive) bv[i] = no_index;
  });
  return {std::move(best), std::move(score)};
}

/// Per voxel of `index` (its order): the highest cosine of an owner's CLIP feature with `text`
/// (C values), for heat maps.
template <execution_policy P, class M = memory_space_t<P>>
buffer<float, M> voxel_scores(const P& policy, const instance_map<M>& map,
                              const voxel_index<M>& index, view<const float> text) {
  constexpr const char* where = "disc::voxel_scores";
  require(text.size() == map.clip().channels(), where,
          "text has " + std::to_string(text.size()) + " values for "
              + std::to_string(map.clip().channels()) + " CLIP channels");
  const auto per_id = detail::alive_scores(policy, map, text, where);
  buffer<float, M> out(policy, index.size());
  auto ov = out.view();
  auto st = index.starts();
  auto owners = index.owners();
  auto sc = per_id.view();
  for_each_index(policy, index.size(), [=] DISC_HD(std::size_t r) {
    float best = -std::numeric_limits<float>::infinity();
    for (std::uint32_t j = st[r]; j < st[r + 1]; ++j)
      best = sc[owners[j]] > best ? sc[owners[j]] : best;
    ov[r] = best;
  });
  return out;
}

/// Per point: the smallest alive instance id owning the point's voxel, or instance_record::none
/// (also for non-finite points and points outside the key range).
template <execution_policy P, viewable Points, class M = memory_space_t<P>>
buffer<std::uint32_t, M> instance_at(const P& policy, const voxel_index<M>& index,
                                     Points&& points_arg) {
  const view<const vec3f> points = as_view(points_arg);
  detail::require_accessible(policy, points, "disc::instance_at", "points");
  buffer<std::uint32_t, M> out(policy, points.size());
  auto ov = out.view();
  const auto ref = index.ref();
  const float size = index.voxel_size();
  for_each_index(policy, points.size(), [=] DISC_HD(std::size_t i) {
    voxel_key k;
    std::uint32_t b = 0, e = 0;
    if (voxel_of(points[i], size, k) == voxel_status::ok) ref.owners_of(k, b, e);
    ov[i] = b < e ? ref.owners[b] : instance_record::none;
  });
  return out;
}

/// The alive instances whose box meets `box`, ascending. Throws disc::error for an invalid box.
template <execution_policy P, class M = memory_space_t<P>>
buffer<std::uint32_t, M> instances_in_box(const P& policy, const instance_map<M>& map,
                                          const aabb<float>& box) {
  require(is_valid(box), "disc::instances_in_box", "the box is not finite with min <= max");
  buffer<std::uint32_t, M> out(policy, map.size());
  auto rec = map.records();
  const std::size_t n = select_indices(policy, map.size(), out, [=] DISC_HD(std::uint32_t i) {
    return rec[i].alive && intersects(rec[i].box, box);
  });
  out.resize(policy, n);
  return out;
}

}  // namespace disc

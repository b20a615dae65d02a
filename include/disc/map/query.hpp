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

/// Score i of the N x T score matrix (t texts per id) becomes -inf when its id is not alive.
struct clear_dead_scores {
  view<const instance_record> records;
  view<float> scores;
  std::size_t texts;
  DISC_HD void operator()(std::size_t i) const {
    if (!records[i / texts].alive) scores[i] = -std::numeric_limits<float>::infinity();
  }
};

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
  for_each_index(policy, n * t, clear_dead_scores{map.records(), scores.view(), t});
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

namespace detail {
/// The best class of id i becomes no_index when i is not alive.
struct clear_dead_labels {
  view<const instance_record> records;
  view<std::uint32_t> best;
  DISC_HD void operator()(std::size_t i) const {
    if (!records[i].alive) best[i] = no_index;
  }
};
}  // namespace detail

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
  for_each_index(policy, map.size(), detail::clear_dead_labels{map.records(), best.view()});
  return {std::move(best), std::move(score)};
}

namespace detail {
/// out[r] = the highest score among the owners of voxel r (owners[starts[r], starts[r + 1])).
struct best_owner_score {
  view<float> out;
  view<const std::uint32_t> starts;
  view<const std::uint32_t> owners;
  view<const float> scores;
  DISC_HD void operator()(std::size_t r) const {
    float best = -std::numeric_limits<float>::infinity();
    for (std::uint32_t j = starts[r]; j < starts[r + 1]; ++j)
      best = scores[owners[j]] > best ? scores[owners[j]] : best;
    out[r] = best;
  }
};
}  // namespace detail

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
  for_each_index(
      policy, index.size(),
      detail::best_owner_score{out.view(), index.starts(), index.owners(), per_id.view()});
  return out;
}

namespace detail {
/// out[i] = the first (smallest) owner of point i's voxel in the index, or instance_record::none.
template <memory_space M>
struct instance_at_point {
  view<const vec3f> points;
  view<std::uint32_t> out;
  typename voxel_index<M>::ref_type ref;
  float voxel_size;
  DISC_HD void operator()(std::size_t i) const {
    voxel_key k;
    std::uint32_t b = 0, e = 0;
    if (voxel_of(points[i], voxel_size, k) == voxel_status::ok) ref.owners_of(k, b, e);
    out[i] = b < e ? ref.owners[b] : instance_record::none;
  }
};
}  // namespace detail

/// Per point: the smallest alive instance id owning the point's voxel, or instance_record::none
/// (also for non-finite points and points outside the key range).
template <execution_policy P, viewable Points, class M = memory_space_t<P>>
buffer<std::uint32_t, M> instance_at(const P& policy, const voxel_index<M>& index,
                                     Points&& points_arg) {
  const view<const vec3f> points = as_view(points_arg);
  detail::require_accessible(policy, points, "disc::instance_at", "points");
  buffer<std::uint32_t, M> out(policy, points.size());
  for_each_index(policy, points.size(),
                 detail::instance_at_point<M>{points, out.view(), index.ref(), index.voxel_size()});
  return out;
}

namespace detail {
/// Whether instance i is alive and its box meets `box`.
struct is_alive_in_box {
  view<const instance_record> records;
  aabb<float> box;
  DISC_HD bool operator()(std::uint32_t i) const {
    return records[i].alive && intersects(records[i].box, box);
  }
};
}  // namespace detail

/// The alive instances whose box meets `box`, ascending. Throws disc::error for an invalid box.
template <execution_policy P, class M = memory_space_t<P>>
buffer<std::uint32_t, M> instances_in_box(const P& policy, const instance_map<M>& map,
                                          const aabb<float>& box) {
  require(is_valid(box), "disc::instances_in_box", "the box is not finite with min <= max");
  buffer<std::uint32_t, M> out(policy, map.size());
  const std::size_t n =
      select_indices(policy, map.size(), out, detail::is_alive_in_box{map.records(), box});
  out.resize(policy, n);
  return out;
}

}  // namespace disc

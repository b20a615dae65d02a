// Nearest-neighbour association between two point sets on either backend (through disc::lbvh
// over point boxes), label transfer and voting along it, and the protocols' confusion matrix of
// a predicted and a ground-truth point cloud of different sizes.
#pragma once

#include <disc/eval/confusion.hpp>
#include <disc/eval/semseg_metrics.hpp>
#include <disc/spatial/lbvh.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>

namespace disc::eval {

/// The index of a neighbour that does not exist (fewer reference points than k, or none within
/// the radius).
inline constexpr std::uint32_t no_neighbour = 0xFFFFFFFFu;

/// For each of `queries` points, its `k` nearest reference points in memory space M: query q's
/// are `indices[q * k, (q + 1) * k)` ascending by (squared distance, index), with squared
/// distances `distances[...]`; missing ones are `no_neighbour` with distance +inf, at the end.
template <class T, memory_space M>
struct neighbours {
  std::size_t k = 0;
  std::size_t queries = 0;
  std::size_t reference_size = 0;
  buffer<std::uint32_t, M> indices;
  buffer<T, M> distances;
};

namespace detail {

template <class T>
struct point_box {
  const vec3<T>* points;
  aabb<T>* boxes;
  DISC_HD void operator()(std::size_t i) const { boxes[i] = aabb<T>{points[i], points[i]}; }
};

/// Pads the tree's min(k, n) results to k columns and drops those beyond the radius.
template <class T>
struct pad_pass {
  const std::uint32_t* found;
  const T* found_d;
  std::size_t found_k;
  std::size_t k;
  T r2;
  std::uint32_t* indices;
  T* distances;
  DISC_HD void operator()(std::size_t q) const {
    for (std::size_t j = 0; j < k; ++j) {
      const bool ok = j < found_k && found_d[q * found_k + j] <= r2;
      indices[q * k + j] = ok ? found[q * found_k + j] : no_neighbour;
      distances[q * k + j] = ok ? found_d[q * found_k + j] : T(INFINITY);
    }
  }
};

/// The most frequent label >= 0 among a query's neighbours, ties to the smaller label; -1 when
/// no neighbour has one.
struct vote_pass {
  const std::uint32_t* indices;
  const std::int32_t* labels;
  std::size_t k;
  std::int32_t* out;
  DISC_HD void operator()(std::size_t q) const {
    const std::uint32_t* nb = indices + q * k;
    std::int32_t best = unlabelled;
    std::size_t best_count = 0;
    for (std::size_t j = 0; j < k; ++j) {
      if (nb[j] == no_neighbour) continue;
      const std::int32_t l = labels[nb[j]];
      if (l < 0) continue;
      std::size_t c = 0;
      for (std::size_t i = 0; i < k; ++i)
        c += nb[i] != no_neighbour && labels[nb[i]] == l;
      if (c > best_count || (c == best_count && l < best)) best = l, best_count = c;
    }
    out[q] = best;
  }
};

struct mark_classes {
  const std::int32_t* labels;
  std::uint32_t* flags;
  DISC_HD void operator()(std::size_t i) const {
    if (labels[i] >= 0) atomic_store(flags[labels[i]], 1u);
  }
};

template <execution_policy P, class T>
void check_points(const P& policy, view<const vec3<T>> points, const char* where,
                  const char* name) {
  const auto bad =
      transform_reduce(policy, points.size(), disc::detail::invalid_point_index<T>{points.data()},
                       disc::detail::no_invalid_box, minimum{});
  if (bad == disc::detail::no_invalid_box) return;
  throw error(where, std::string(name) + " point " + std::to_string(bad)
                         + " has a coordinate that is NaN or infinite");
}

template <class V>
struct point_scalar;
template <class T>
struct point_scalar<vec3<T>> {
  using type = T;
};

}  // namespace detail

/// The `k` nearest `reference` points of every point of `queries` (vec3<float> or vec3<double>
/// views in the policy's memory), ties to the smaller reference index, keeping only those at
/// distance <= `radius` (default: any distance). Exact: the squared distances are those of
/// disc::lbvh::query_nearest over the reference points' boxes. An empty reference set gives
/// no neighbours. Throws `disc::error` ("disc::eval::find_nearest: ...") for k == 0, a radius
/// that is negative or NaN, a point with a NaN or infinite coordinate (naming the set and the
/// index), 2^31 reference points or more, or a view the policy cannot reach.
template <execution_policy P, viewable Queries, viewable Reference>
auto find_nearest(const P& policy, Queries&& queries_arg, Reference&& reference_arg,
                  std::size_t k = 1, double radius = std::numeric_limits<double>::infinity()) {
  using V = std::remove_const_t<element_t<Queries>>;
  using T = typename detail::point_scalar<V>::type;
  using M = memory_space_t<P>;
  static_assert(std::is_same_v<V, std::remove_const_t<element_t<Reference>>>,
                "disc::eval::find_nearest: queries and reference have one point type");
  constexpr const char* where = "disc::eval::find_nearest";
  const auto queries = view<const V>(as_view(queries_arg));
  const auto reference = view<const V>(as_view(reference_arg));
  require(k != 0, where, "k must be at least 1");
  require(radius >= 0, where, "radius must be >= 0 (and not NaN)");
  require(reference.size() < (std::size_t{1} << 31) && queries.size() < (std::size_t{1} << 32),
          where, "at most 2^31 - 1 reference and 2^32 - 1 query points");
  disc::detail::require_accessible(policy, queries, where, "queries");
  disc::detail::require_accessible(policy, reference, where, "reference");
  detail::check_points(policy, queries, where, "query");
  detail::check_points(policy, reference, where, "reference");
  const std::size_t m = queries.size(), n = reference.size();
  neighbours<T, M> out{k, m, n, buffer<std::uint32_t, M>(policy, m * k),
                       buffer<T, M>(policy, m * k)};
  const T r = static_cast<T>(radius);
  const T r2 = r * r;
  if (n == 0 || m == 0) {
    fill(policy, out.indices, no_neighbour);
    fill(policy, out.distances, T(INFINITY));
    return out;
  }
  buffer<aabb<T>, M> boxes(policy, n);
  for_each_index(policy, n, detail::point_box<T>{reference.data(), boxes.data()});
  const lbvh<T, M> tree(policy, boxes);
  const auto found = tree.query_nearest(policy, queries, k);
  for_each_index(policy, m,
                 detail::pad_pass<T>{found.indices.data(), found.distances.data(), found.k, k, r2,
                                     out.indices.data(), out.distances.data()});
  return out;
}

/// Per query, the majority label among its neighbours' `labels` (one int32 per reference point,
/// in the policy's memory; labels < 0 do not vote), ties to the smaller label, -1 when no
/// neighbour votes. With k = 1 it is the nearest point's label: ConceptGraphs' transfer; with
/// k = 5, HOV-SG's vote. Throws `disc::error` ("disc::eval::neighbour_labels: ...") when labels
/// does not hold one label per reference point.
template <execution_policy P, class T, viewable Labels>
buffer<std::int32_t, memory_space_t<P>> neighbour_labels(const P& policy,
                                                         const neighbours<T, memory_space_t<P>>& nb,
                                                         Labels&& labels_arg) {
  constexpr const char* where = "disc::eval::neighbour_labels";
  const auto labels = view<const std::int32_t>(as_view(labels_arg));
  disc::detail::require_equal_sizes(labels.size(), nb.reference_size, where, "labels",
                                    "the reference set");
  disc::detail::require_accessible(policy, labels, where, "labels");
  buffer<std::int32_t, memory_space_t<P>> out(policy, nb.queries);
  for_each_index(policy, nb.queries,
                 detail::vote_pass{nb.indices.data(), labels.data(), nb.k, out.data()});
  return out;
}

/// How point_cloud_confusion associates the clouds: `k` neighbours (0: the protocol's, 1 for
/// ConceptGraphs and 5 for HOV-SG) within `radius` (default: any distance).
struct association_options {
  std::size_t k = 0;
  double radius = std::numeric_limits<double>::infinity();
};

/// The confusion matrix of a predicted cloud (`pred_points`, `pred_labels`) against a
/// ground-truth cloud (`gt_points`, `gt_labels`) of other sizes, per protocol:
/// - conceptgraphs: every predicted point takes the label of its nearest ground-truth point (a
///   point with none within the radius is dropped); every class of `gt_labels` is marked
///   present. Resample the prediction onto a reconstruction first with find_nearest and
///   neighbour_labels where the protocol asks for it.
/// - hovsg: every ground-truth point takes the majority label of its k nearest predicted points
///   (none within the radius: unpredicted, a miss).
/// Labels are int32 in [-1, classes), -1 = unlabelled, all in the policy's memory. Throws
/// `disc::error` ("disc::eval::point_cloud_confusion: ...") for label arrays whose sizes differ
/// from their clouds, labels out of range, and as find_nearest does. Blocks.
template <execution_policy P, viewable GtPoints, viewable GtLabels, viewable PredPoints,
          viewable PredLabels>
confusion_matrix point_cloud_confusion(const P& policy, GtPoints&& gt_points_arg,
                                       GtLabels&& gt_labels_arg, PredPoints&& pred_points_arg,
                                       PredLabels&& pred_labels_arg, std::size_t classes,
                                       protocol kind = protocol::conceptgraphs,
                                       const association_options& options = {}) {
  constexpr const char* where = "disc::eval::point_cloud_confusion";
  const auto gt_points = as_view(gt_points_arg);
  const auto pred_points = as_view(pred_points_arg);
  const auto gt_labels = view<const std::int32_t>(as_view(gt_labels_arg));
  const auto pred_labels = view<const std::int32_t>(as_view(pred_labels_arg));
  require(classes > 0 && classes < (1u << 16), where, "classes must be in [1, 65536)");
  disc::detail::require_equal_sizes(gt_labels.size(), gt_points.size(), where, "gt_labels",
                                    "gt_points");
  disc::detail::require_equal_sizes(pred_labels.size(), pred_points.size(), where, "pred_labels",
                                    "pred_points");
  disc::detail::require_accessible(policy, gt_labels, where, "gt_labels");
  disc::detail::require_accessible(policy, pred_labels, where, "pred_labels");
  detail::check_labels(policy, gt_labels, classes, where, "gt");
  detail::check_labels(policy, pred_labels, classes, where, "pred");
  const bool cg = kind == protocol::conceptgraphs;
  const std::size_t k = options.k != 0 ? options.k : (cg ? 1 : 5);
  confusion_matrix out;
  if (cg) {
    const auto nb = find_nearest(policy, pred_points, gt_points, k, options.radius);
    out = confusion(policy, neighbour_labels(policy, nb, gt_labels), pred_labels, classes);
  } else {
    const auto nb = find_nearest(policy, gt_points, pred_points, k, options.radius);
    out = confusion(policy, gt_labels, neighbour_labels(policy, nb, pred_labels), classes);
  }
  buffer<std::uint32_t, memory_space_t<P>> flags(policy, classes);
  fill(policy, flags, 0u);
  for_each_index(policy, gt_labels.size(), detail::mark_classes{gt_labels.data(), flags.data()});
  const auto present = to_host(policy, flags);
  for (std::size_t c = 0; c < classes; ++c)
    if (present[c] != 0) out.mark_present(c);
  return out;
}

}  // namespace disc::eval

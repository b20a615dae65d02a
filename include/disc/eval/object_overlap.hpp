// The HOV-SG object overlap between predicted and ground-truth objects (point sets in CSR form)
// on either backend: the larger of the two directional fractions of points that have a point of
// the other object within a radius, computed only for pairs whose boxes intersect.
#pragma once

#include <disc/eval/association.hpp>
#include <disc/spatial/lbvh.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

namespace disc::eval {

namespace detail {

/// The box of each object's points (aabb::empty() for an object without points).
template <class T>
struct object_box_pass {
  const vec3<T>* points;
  const std::size_t* offsets;
  aabb<T>* boxes;
  DISC_HD void operator()(std::size_t o) const {
    aabb<T> b = aabb<T>::empty();
    for (std::size_t i = offsets[o]; i < offsets[o + 1]; ++i)
      b = expand(b, points[i]);
    boxes[o] = b;
  }
};

/// For point i of object owner[i]: for each candidate pair slot of that object, whether some
/// point of the pair's other object lies within the radius (counts[slot] += 1 if so).
template <class T>
struct reach_pass {
  const vec3<T>* points;
  const std::uint32_t* owner;
  const std::size_t* slot_offsets;  // per object, its range in `slots`
  const std::uint32_t* slots;       // pair slots
  const std::uint32_t* partner;     // per slot, the other object
  lbvh_ref<T> other_tree;
  const vec3<T>* other_points;
  const std::uint32_t* other_owner;
  T radius;
  unsigned long long* counts;
  DISC_HD void operator()(std::size_t i) const {
    const vec3<T> p = points[i];
    const std::uint32_t a = owner[i];
    const aabb<T> query = inflate(aabb<T>{p, p}, radius);
    const T r2 = radius * radius;
    for (std::size_t s = slot_offsets[a]; s < slot_offsets[a + 1]; ++s) {
      const std::uint32_t slot = slots[s], b = partner[slot];
      bool found = false;
      other_tree.for_each_overlap(query, [&](std::uint32_t j) {
        if (other_owner[j] != b) return true;
        const vec3<T> q = other_points[j];
        found = disc::detail::sum_of_squares(q.x - p.x, q.y - p.y, q.z - p.z) <= r2;
        return !found;
      });
      if (found) atomic_fetch_add(counts[slot], 1ull);
    }
  }
};

/// Checks a CSR offset array against its point count; returns the object count.
inline std::size_t check_offsets(std::span<const std::size_t> offsets, std::size_t points,
                                 const char* where, const char* name) {
  require(!offsets.empty() && offsets[0] == 0 && offsets.back() == points, where,
          std::string(name) + " offsets must start at 0 and end at the point count "
              + std::to_string(points));
  for (std::size_t o = 1; o < offsets.size(); ++o) {
    require(offsets[o - 1] <= offsets[o], where,
            std::string(name) + " offsets decrease at object " + std::to_string(o - 1));
  }
  require(offsets.size() - 1 < (std::size_t{1} << 31), where, "too many objects");
  return offsets.size() - 1;
}

inline std::vector<std::uint32_t> owners(std::span<const std::size_t> offsets) {
  std::vector<std::uint32_t> out(offsets.back());
  for (std::size_t o = 0; o + 1 < offsets.size(); ++o)
    for (std::size_t i = offsets[o]; i < offsets[o + 1]; ++i)
      out[i] = static_cast<std::uint32_t>(o);
  return out;
}

/// One side of the computation in the policy's memory: owners, offsets, boxes and the tree.
template <class T, memory_space M>
struct object_side {
  buffer<std::uint32_t, M> owner;
  buffer<std::size_t, M> offsets;
  std::vector<aabb<T>> boxes;  // host copies, for the candidate pairs
  lbvh<T, M> tree;
};

template <class P, class T>
object_side<T, memory_space_t<P>> make_side(const P& policy, view<const vec3<T>> points,
                                            std::span<const std::size_t> offsets) {
  using M = memory_space_t<P>;
  object_side<T, M> s{to_buffer(policy, owners(offsets)), to_buffer(policy, offsets), {}, {}};
  const std::size_t n = offsets.size() - 1;
  buffer<aabb<T>, M> boxes(policy, n);
  for_each_index(policy, n, object_box_pass<T>{points.data(), s.offsets.data(), boxes.data()});
  s.boxes = to_host(policy, boxes);
  buffer<aabb<T>, M> point_boxes(policy, points.size());
  for_each_index(policy, points.size(), point_box<T>{points.data(), point_boxes.data()});
  s.tree.build(policy, point_boxes);
  return s;
}

}  // namespace detail

/// The P x G row-major overlap matrix of P predicted objects (points `pred_points`, object o
/// holding points [pred_offsets[o], pred_offsets[o + 1])) and G ground-truth objects (likewise):
/// overlap(a, b) = max(fraction of a's points with a point of b within `radius`, fraction of
/// b's points with a point of a within `radius`) when the boxes of a and b intersect (closed
/// boxes), else 0; an object without points has fraction 0. Points are vec3<float> or
/// vec3<double> in the policy's memory, offsets on the host; distances are compared squared
/// (<= radius^2), exactly as find_nearest does, so both backends agree. Throws `disc::error`
/// ("disc::eval::object_overlaps: ...") for offsets that do not start at 0, decrease or do not
/// end at the point count, a negative or non-finite radius, or a NaN or infinite coordinate.
template <execution_policy P, viewable PredPoints, viewable GtPoints>
std::vector<double> object_overlaps(const P& policy, PredPoints&& pred_points_arg,
                                    std::span<const std::size_t> pred_offsets,
                                    GtPoints&& gt_points_arg,
                                    std::span<const std::size_t> gt_offsets, double radius = 0.02) {
  using V = std::remove_const_t<element_t<PredPoints>>;
  using T = typename detail::point_scalar<V>::type;
  constexpr const char* where = "disc::eval::object_overlaps";
  const auto pred_points = view<const V>(as_view(pred_points_arg));
  const auto gt_points = view<const V>(as_view(gt_points_arg));
  require(radius >= 0 && std::isfinite(radius), where, "radius must be finite and >= 0");
  require(pred_points.size() < (std::size_t{1} << 31) && gt_points.size() < (std::size_t{1} << 31),
          where, "at most 2^31 - 1 points a side");
  const std::size_t np = detail::check_offsets(pred_offsets, pred_points.size(), where, "pred");
  const std::size_t ng = detail::check_offsets(gt_offsets, gt_points.size(), where, "gt");
  disc::detail::require_accessible(policy, pred_points, where, "pred_points");
  disc::detail::require_accessible(policy, gt_points, where, "gt_points");
  detail::check_points(policy, pred_points, where, "pred");
  detail::check_points(policy, gt_points, where, "gt");
  std::vector<double> out(np * ng, 0.0);
  if (np == 0 || ng == 0) return out;
  const auto pred = detail::make_side(policy, pred_points, pred_offsets);
  const auto gt = detail::make_side(policy, gt_points, gt_offsets);
  // Candidate pairs (box test on the host: P x G is small), listed by pred and by gt object.
  std::vector<std::uint32_t> pair_pred, pair_gt;
  std::vector<std::size_t> by_pred(np + 1, 0), by_gt(ng + 1, 0);
  for (std::size_t a = 0; a < np; ++a) {
    for (std::size_t b = 0; b < ng; ++b) {
      if (!intersects(pred.boxes[a], gt.boxes[b])) continue;
      pair_pred.push_back(static_cast<std::uint32_t>(a));
      pair_gt.push_back(static_cast<std::uint32_t>(b));
      ++by_pred[a + 1];
      ++by_gt[b + 1];
    }
  }
  const std::size_t pairs = pair_pred.size();
  if (pairs == 0) return out;
  for (std::size_t a = 0; a < np; ++a)
    by_pred[a + 1] += by_pred[a];
  for (std::size_t b = 0; b < ng; ++b)
    by_gt[b + 1] += by_gt[b];
  std::vector<std::uint32_t> pred_slots(pairs), gt_slots(pairs);
  std::vector<std::size_t> fill_gt(by_gt.begin(), by_gt.end() - 1);
  for (std::size_t s = 0; s < pairs; ++s) {
    pred_slots[s] = static_cast<std::uint32_t>(s);  // pairs are already in pred order
    gt_slots[fill_gt[pair_gt[s]]++] = static_cast<std::uint32_t>(s);
  }
  const auto d_by_pred = to_buffer(policy, by_pred), d_by_gt = to_buffer(policy, by_gt);
  const auto d_pred_slots = to_buffer(policy, pred_slots), d_gt_slots = to_buffer(policy, gt_slots);
  const auto d_pair_pred = to_buffer(policy, pair_pred), d_pair_gt = to_buffer(policy, pair_gt);
  buffer<unsigned long long, memory_space_t<P>> counts(policy, 2 * pairs);
  fill(policy, counts, 0ull);
  const T r = static_cast<T>(radius);
  for_each_index(policy, pred_points.size(),
                 detail::reach_pass<T>{pred_points.data(), pred.owner.data(), d_by_pred.data(),
                                       d_pred_slots.data(), d_pair_gt.data(), gt.tree.ref(),
                                       gt_points.data(), gt.owner.data(), r, counts.data()});
  for_each_index(
      policy, gt_points.size(),
      detail::reach_pass<T>{gt_points.data(), gt.owner.data(), d_by_gt.data(), d_gt_slots.data(),
                            d_pair_pred.data(), pred.tree.ref(), pred_points.data(),
                            pred.owner.data(), r, counts.data() + pairs});
  const auto c = to_host(policy, counts);
  for (std::size_t s = 0; s < pairs; ++s) {
    const std::size_t a = pair_pred[s], b = pair_gt[s];
    const auto size_a = static_cast<double>(pred_offsets[a + 1] - pred_offsets[a]);
    const auto size_b = static_cast<double>(gt_offsets[b + 1] - gt_offsets[b]);
    const double fa = static_cast<double>(c[s]) / size_a;  // a non-empty: its box intersects
    const double fb = static_cast<double>(c[pairs + s]) / size_b;
    out[a * ng + b] = fa > fb ? fa : fb;
  }
  return out;
}

}  // namespace disc::eval

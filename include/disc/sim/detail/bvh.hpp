// The renderer's acceleration structure: a binary BVH over primitive bounds, built once on the
// host (binned SAH over three axes, median splits below a depth limit so a 64-entry stack always
// suffices) with both children's boxes stored in the parent, traversed near-first per ray.
#pragma once

#include <disc/core/config.hpp>
#include <disc/sim/detail/intersect.hpp>
#include <disc/sim/scene_types.hpp>

#include <algorithm>
#include <cstdint>
#include <vector>

namespace disc::sim::detail {

/// A primitive in BVH leaf order; `index` is its position in scene::primitives (ties at equal
/// depth go to the lower index, so any traversal order gives the same image).
struct render_primitive {
  vec3f lo, hi;
  std::uint32_t instance = 0, class_id = 0, index = 0, kind = 0;
};

inline constexpr std::uint32_t leaf_flag = 0x80000000u, no_child = 0xffffffffu;
inline constexpr std::uint32_t max_leaf = 4;
inline constexpr int stack_size = 64, sah_depth_limit = 40;

/// Child c is an inner node (child[c] < leaf_flag), a leaf ((first << 3) | (count - 1) with the
/// flag set) or absent (no_child).
struct bvh_node {
  vec3f lo[2], hi[2];
  std::uint32_t child[2] = {no_child, no_child};
};

inline float half_area(const aabb<float>& b) {
  const float x = b.max.x - b.min.x, y = b.max.y - b.min.y, z = b.max.z - b.min.z;
  return x * y + y * z + z * x;
}

class bvh_builder {
 public:
  explicit bvh_builder(std::vector<aabb<float>> boxes) : boxes_(std::move(boxes)) {
    order_.resize(boxes_.size());
    for (std::uint32_t i = 0; i < order_.size(); ++i)
      order_[i] = i;
  }
  /// Builds the tree; node 0 is the root. order() maps leaf positions to input indices.
  void build() {
    nodes_.assign(1, bvh_node{});
    if (order_.empty()) return;
    const auto n = static_cast<std::uint32_t>(order_.size());
    if (n <= max_leaf) {
      set_child(0, 0, 0, n, leaf(0, n));
      return;
    }
    split_into(0, 0, n, 0);
  }
  [[nodiscard]] const std::vector<bvh_node>& nodes() const { return nodes_; }
  [[nodiscard]] const std::vector<std::uint32_t>& order() const { return order_; }

 private:
  static std::uint32_t leaf(std::uint32_t first, std::uint32_t count) {
    return leaf_flag | (first << 3) | (count - 1);
  }
  aabb<float> range_bounds(std::uint32_t b, std::uint32_t e) const {
    aabb<float> r = aabb<float>::empty();
    for (std::uint32_t i = b; i < e; ++i)
      r = merge(r, boxes_[order_[i]]);
    return r;
  }
  void set_child(std::uint32_t node, int c, std::uint32_t b, std::uint32_t e, std::uint32_t code) {
    const aabb<float> r = range_bounds(b, e);
    // Slightly conservative boxes: a curved primitive's rounded hit may lie a hair outside its
    // exact bounds, and the tree must never cull the nearest hit.
    const float m = 1e-4f
                    * (1.0f
                       + std::max({std::abs(r.min.x), std::abs(r.min.y), std::abs(r.min.z),
                                   std::abs(r.max.x), std::abs(r.max.y), std::abs(r.max.z)}));
    nodes_[node].lo[c] = {r.min.x - m, r.min.y - m, r.min.z - m};
    nodes_[node].hi[c] = {r.max.x + m, r.max.y + m, r.max.z + m};
    nodes_[node].child[c] = code;
  }
  static vec3f centre(const aabb<float>& b) {
    return {0.5f * (b.min.x + b.max.x), 0.5f * (b.min.y + b.max.y), 0.5f * (b.min.z + b.max.z)};
  }
  /// Splits [b, e) into the two children of `node`.
  void split_into(std::uint32_t node, std::uint32_t b, std::uint32_t e, int depth) {
    const std::uint32_t mid = choose_split(b, e, depth);
    const std::uint32_t parts[3] = {b, mid, e};
    for (int c = 0; c < 2; ++c) {
      const std::uint32_t cb = parts[c], ce = parts[c + 1];
      if (ce - cb <= max_leaf) {
        set_child(node, c, cb, ce, leaf(cb, ce - cb));
        continue;
      }
      const auto child = static_cast<std::uint32_t>(nodes_.size());
      nodes_.push_back(bvh_node{});
      set_child(node, c, cb, ce, child);
      split_into(child, cb, ce, depth + 1);
    }
  }
  /// Reorders [b, e) and returns the split position (strictly inside the range).
  std::uint32_t choose_split(std::uint32_t b, std::uint32_t e, int depth) {
    aabb<float> cb = aabb<float>::empty();
    for (std::uint32_t i = b; i < e; ++i) {
      const vec3f c = centre(boxes_[order_[i]]);
      cb = merge(cb, aabb<float>{c, c});
    }
    constexpr int bins = 16;
    float best_cost = std::numeric_limits<float>::infinity();
    int best_axis = -1, best_bin = 0;
    for (int axis = 0; axis < 3 && depth < sah_depth_limit; ++axis) {
      const float lo = cb.min[axis], ext = cb.max[axis] - lo;
      if (!(ext > 0)) continue;
      aabb<float> bb[bins];
      std::uint32_t cnt[bins] = {};
      for (auto& x : bb)
        x = aabb<float>::empty();
      for (std::uint32_t i = b; i < e; ++i) {
        const int k = std::min(
            bins - 1, static_cast<int>((centre(boxes_[order_[i]])[axis] - lo) / ext * bins));
        bb[k] = merge(bb[k], boxes_[order_[i]]);
        ++cnt[k];
      }
      aabb<float> left = aabb<float>::empty();
      std::uint32_t nl = 0;
      for (int k = 0; k + 1 < bins; ++k) {
        left = merge(left, bb[k]);
        nl += cnt[k];
        aabb<float> right = aabb<float>::empty();
        std::uint32_t nr = 0;
        for (int q = k + 1; q < bins; ++q)
          right = merge(right, bb[q]), nr += cnt[q];
        if (nl == 0 || nr == 0) continue;
        const float cost =
            half_area(left) * static_cast<float>(nl) + half_area(right) * static_cast<float>(nr);
        if (cost < best_cost) best_cost = cost, best_axis = axis, best_bin = k;
      }
    }
    auto first = order_.begin() + b, last = order_.begin() + e;
    if (best_axis >= 0) {
      const float lo = cb.min[best_axis], ext = cb.max[best_axis] - lo;
      auto it = std::partition(first, last, [&](std::uint32_t i) {
        return std::min(bins - 1,
                        static_cast<int>((centre(boxes_[i])[best_axis] - lo) / ext * bins))
               <= best_bin;
      });
      return static_cast<std::uint32_t>(it - order_.begin());
    }
    // Median split on the widest centroid axis (deep trees, or all centroids equal).
    int axis = 0;
    for (int a = 1; a < 3; ++a)
      if (cb.max[a] - cb.min[a] > cb.max[axis] - cb.min[axis]) axis = a;
    const std::uint32_t mid = b + (e - b) / 2;
    std::nth_element(first, order_.begin() + mid, last, [&](std::uint32_t x, std::uint32_t y) {
      const float cx = centre(boxes_[x])[axis], cy = centre(boxes_[y])[axis];
      return cx < cy || (cx == cy && x < y);
    });
    return mid;
  }

  std::vector<aabb<float>> boxes_;
  std::vector<std::uint32_t> order_;
  std::vector<bvh_node> nodes_;
};

/// The nearest hit of a ray: parameter t (camera-frame depth for the renderer's rays) and the
/// hit primitive's position in leaf order; prim == no_child when nothing is hit.
struct hit {
  float t = no_hit;
  std::uint32_t prim = no_child;
  std::uint32_t index = no_child;  ///< scene order, the tie-breaker
  bool lost = false;               ///< the traversal broke its bounds (a corrupt tree): no result
};

DISC_HD inline void test_leaf(const ray& r, const render_primitive* prims, std::uint32_t code,
                              hit& h) {
  const std::uint32_t first = (code & ~leaf_flag) >> 3, count = (code & 7u) + 1;
  for (std::uint32_t k = first; k < first + count; ++k) {
    const render_primitive& p = prims[k];
    const float t = hit_primitive(r, static_cast<shape>(p.kind), p.lo, p.hi);
    if (t < h.t || (t == h.t && t < no_hit && p.index < h.index)) h = {t, k, p.index};
  }
}

/// The nearest hit over every primitive (ties to the lowest scene index). A tree visits each of
/// its `node_count` inner nodes at most once and never needs more than stack_size entries; a
/// traversal that would break either bound returns a hit marked lost instead of looping or
/// writing past its stack, so callers can report it.
DISC_HD inline hit trace(const ray& r, const bvh_node* nodes, const render_primitive* prims,
                         std::uint32_t node_count) {
  hit h;
  std::uint32_t stack[stack_size];
  float stack_t[stack_size];
  int sp = 0;
  std::uint32_t node = 0;
  for (std::uint32_t steps = 0;; ++steps) {
    if (steps >= node_count || node >= node_count || sp >= stack_size) {
      h = hit{};
      h.lost = true;
      return h;
    }
    const bvh_node& n = nodes[node];
    float te[2];
    bool in[2];
    for (int c = 0; c < 2; ++c) {
      float t0 = 0.0f, t1 = h.t;
      in[c] = n.child[c] != no_child && clip_box(r, n.lo[c], n.hi[c], t0, t1);
      te[c] = t0;
      if (in[c] && (n.child[c] & leaf_flag)) {
        test_leaf(r, prims, n.child[c], h);
        in[c] = false;
      }
    }
    if (in[0] && in[1]) {
      const int near = te[1] < te[0] ? 1 : 0;
      stack[sp] = n.child[1 - near];
      stack_t[sp++] = te[1 - near];
      node = n.child[near];
      continue;
    }
    if (in[0] || in[1]) {
      node = n.child[in[0] ? 0 : 1];
      continue;
    }
    // Subtrees entered beyond the nearest hit found since they were pushed are skipped.
    do {
      if (sp == 0) return h;
      node = stack[--sp];
    } while (stack_t[sp] > h.t);
  }
}

}  // namespace disc::sim::detail

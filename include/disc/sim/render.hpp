// disc::sim::render: ray casting of a synthetic scene for a pinhole camera into a depth image
// (float metres, 0 = no hit), ground-truth instance ids and class ids, on either backend.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/atomic.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/copy.hpp>
#include <disc/core/detail/accessible.hpp>
#include <disc/geometry/camera.hpp>
#include <disc/sim/detail/bvh.hpp>
#include <disc/sim/scene_types.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace disc::sim {

/// A scene's primitives and BVH in memory space M, built once on the host (binned SAH) and
/// copied; what disc::sim::render traces. Move-only.
template <memory_space M>
class render_scene {
 public:
  render_scene() = default;
  /// Builds the BVH of `s` and copies it into the policy's memory. Throws disc::error for a
  /// primitive with non-finite or inverted bounds, an instance id of 0, a cylinder whose
  /// footprint is not square or a sphere whose bounds are not a cube (relative 1e-4), or more
  /// than 2^27 primitives.
  template <policy_for<M> P>
  render_scene(const P& policy, const scene& s) {
    constexpr const char* where = "disc::sim::render_scene";
    const auto& prims = s.primitives;
    require(prims.size() < (1u << 27), where, "at most 2^27 primitives");
    std::vector<aabb<float>> boxes;
    boxes.reserve(prims.size());
    for (std::size_t i = 0; i < prims.size(); ++i) {
      check(prims[i], i, where);
      boxes.push_back(prims[i].bounds);
    }
    detail::bvh_builder builder(std::move(boxes));
    builder.build();
    std::vector<detail::render_primitive> ordered;
    ordered.reserve(prims.size());
    for (std::uint32_t i : builder.order()) {
      const primitive& p = prims[i];
      ordered.push_back({p.bounds.min, p.bounds.max, p.instance, p.class_id, i,
                         static_cast<std::uint32_t>(p.kind)});
    }
    prims_ = to_buffer(policy, ordered);
    nodes_ = to_buffer(policy, builder.nodes());
  }

  [[nodiscard]] std::size_t primitive_count() const { return prims_.size(); }
  [[nodiscard]] std::size_t node_count() const { return nodes_.size(); }
  [[nodiscard]] view<const detail::render_primitive> primitives() const { return prims_.view(); }
  [[nodiscard]] view<const detail::bvh_node> nodes() const { return nodes_.view(); }

 private:
  static void check(const primitive& p, std::size_t i, const char* where) {
    const auto& b = p.bounds;
    const std::string at = "primitive " + std::to_string(i);
    require(is_finite(b.min) && is_finite(b.max), where, at + " has non-finite bounds");
    require(b.min.x <= b.max.x && b.min.y <= b.max.y && b.min.z <= b.max.z, where,
            at + " has min > max");
    require(p.instance != 0, where, at + " has instance id 0 (0 means no hit)");
    const float dx = b.max.x - b.min.x, dy = b.max.y - b.min.y, dz = b.max.z - b.min.z;
    const float tol = 1e-4f * std::max({dx, dy, dz, 1e-3f});
    if (p.kind == shape::cylinder)
      require(std::abs(dx - dy) <= tol, where, at + " is a cylinder without a square footprint");
    if (p.kind == shape::sphere)
      require(std::abs(dx - dy) <= tol && std::abs(dx - dz) <= tol, where,
              at + " is a sphere whose bounds are not a cube");
  }

  buffer<detail::render_primitive, M> prims_;
  buffer<detail::bvh_node, M> nodes_;
};

/// A render_scene in the policy's memory space.
template <execution_policy P>
render_scene<memory_space_t<P>> make_render_scene(const P& policy, const scene& s) {
  return render_scene<memory_space_t<P>>(policy, s);
}

/// Where render writes; each view is empty (not written) or holds width * height values,
/// row-major, in the policy's memory.
struct render_targets {
  view<float> depth;             ///< camera-frame z of the nearest hit in metres, 0 = no hit
  view<std::uint32_t> instance;  ///< instance id of the nearest hit, 0 = no hit
  view<std::uint32_t> class_id;  ///< class id of the nearest hit, 0 = no hit
};

namespace detail {

/// R d for a camera-to-world pose, rounded as written.
DISC_HD inline vec3f rotate_rn(const rigid_transform& T, vec3f d) {
  const float* m = T.m;
  return {add_rn(add_rn(mul_rn(m[0], d.x), mul_rn(m[1], d.y)), mul_rn(m[2], d.z)),
          add_rn(add_rn(mul_rn(m[4], d.x), mul_rn(m[5], d.y)), mul_rn(m[6], d.z)),
          add_rn(add_rn(mul_rn(m[8], d.x), mul_rn(m[9], d.y)), mul_rn(m[10], d.z))};
}

/// The world ray of pixel (u, v): origin the camera centre, direction R ray(u, v), so that the
/// hit parameter is the camera-frame depth.
DISC_HD inline ray pixel_ray(const pinhole_camera& cam, const rigid_transform& pose, int u, int v) {
  const vec3f c{div_rn(sub_rn(static_cast<float>(u), cam.cx), cam.fx),
                div_rn(sub_rn(static_cast<float>(v), cam.cy), cam.fy), 1.0f};
  return make_ray(pose.translation(), rotate_rn(pose, c));
}

/// Casts the ray of pixel i (row-major, w columns) and writes its hit into the non-empty
/// targets of o; a lost traversal counts in lost[0]. No BVH (nodes null): no hit.
struct render_pixel {
  pinhole_camera camera;
  rigid_transform pose;
  std::size_t w;
  const bvh_node* nodes;
  const render_primitive* prims;
  std::uint32_t node_count;
  view<std::uint32_t> lost;
  render_targets o;
  DISC_HD void operator()(std::size_t i) const {
    const ray r = pixel_ray(camera, pose, static_cast<int>(i % w), static_cast<int>(i / w));
    hit h;
    if (nodes != nullptr) h = trace(r, nodes, prims, node_count);
    if (h.lost) atomic_fetch_add(lost[0], 1u);
    const bool found = h.prim != no_child;
    if (!o.depth.empty()) o.depth[i] = found ? h.t : 0.0f;
    if (!o.instance.empty()) o.instance[i] = found ? prims[h.prim].instance : 0u;
    if (!o.class_id.empty()) o.class_id[i] = found ? prims[h.prim].class_id : 0u;
  }
};

}  // namespace detail

/// Ray casts one frame: for every pixel (u, v) the ray from the camera centre through
/// camera.ray(u, v), rotated by `camera_to_world` (OpenCV camera axes: x right, y down, z
/// forward), and its nearest hit over all primitives (ties at equal depth to the primitive
/// first in scene::primitives). Depth is the hit's camera-frame z (so depth_view::metres and the
/// front end take it as is). A camera inside a primitive does not see that primitive. Results
/// are bit-identical on both backends. Throws disc::error for an invalid camera, a pose that is
/// not finite and rigid, a non-empty target of the wrong size or unreachable memory.
template <execution_policy P>
void render(const P& policy, const render_scene<memory_space_t<P>>& s, const pinhole_camera& camera,
            const Eigen::Matrix4f& camera_to_world, const render_targets& out) {
  constexpr const char* where = "disc::sim::render";
  validate(camera, where);
  const rigid_transform pose = to_rigid_transform(camera_to_world, where);
  const std::size_t n = camera.pixel_count();
  auto check = [&](auto v, const char* name) {
    require(v.empty() || v.size() == n, where,
            std::string(name) + " has " + std::to_string(v.size()) + " values but the image has "
                + std::to_string(n) + " pixels");
    disc::detail::require_accessible(policy, v, where, name);
  };
  check(out.depth, "depth");
  check(out.instance, "instance");
  check(out.class_id, "class_id");
  if (out.depth.empty() && out.instance.empty() && out.class_id.empty()) return;
  const auto node_count = static_cast<std::uint32_t>(s.node_count());
  buffer<std::uint32_t, memory_space_t<P>> lost(policy, 1);
  fill(policy, lost, 0u);
  for_each_index(
      policy, n,
      detail::render_pixel{camera, pose, static_cast<std::size_t>(camera.width), s.nodes().data(),
                           s.primitives().data(), node_count, lost.view(), out});
  const std::uint32_t lost_pixels = to_host(policy, lost)[0];
  require(lost_pixels == 0, where,
          "internal: the BVH traversal of " + std::to_string(lost_pixels)
              + " pixels broke its bounds (" + std::to_string(node_count) + " nodes)");
}

/// The three images of one rendered frame, in memory space M.
template <memory_space M>
struct rendered_frame {
  buffer<float, M> depth;
  buffer<std::uint32_t, M> instance;
  buffer<std::uint32_t, M> class_id;
};

/// render into freshly allocated images.
template <execution_policy P>
rendered_frame<memory_space_t<P>> render(const P& policy, const render_scene<memory_space_t<P>>& s,
                                         const pinhole_camera& camera,
                                         const Eigen::Matrix4f& camera_to_world) {
  validate(camera, "disc::sim::render");
  using M = memory_space_t<P>;
  const std::size_t n = camera.pixel_count();
  rendered_frame<M> f{buffer<float, M>(policy, n), buffer<std::uint32_t, M>(policy, n),
                      buffer<std::uint32_t, M>(policy, n)};
  render(policy, s, camera, camera_to_world,
         {f.depth.view(), f.instance.view(), f.class_id.view()});
  return f;
}

}  // namespace disc::sim

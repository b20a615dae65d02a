// disc::sim::coverage_analysis: how much of every ground-truth instance's surface a trajectory
// observed (issue 8, item 6). The full voxel model is the set of (voxel, instance) pairs of
// every instance's exposed surface at the map's voxel size (detail/surface_voxels.hpp); a pair
// is observed when a ray of the renderer, cast from a pose through a pixel, hits that surface in
// that voxel first. Bulk work runs on the policy's backend; results are identical on both.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/atomic.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/copy.hpp>
#include <disc/core/detail/sorted_search.hpp>
#include <disc/core/numeric.hpp>
#include <disc/core/sort.hpp>
#include <disc/geometry/camera.hpp>
#include <disc/sim/detail/surface_voxels.hpp>
#include <disc/sim/render.hpp>
#include <disc/sim/voxel_codes.hpp>

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace disc::sim {

struct coverage_config {
  float voxel_size = 0.025f;  ///< the map's
  int stride = 1;             ///< rays through every stride-th pixel column and row, [1, 64]
  float min_depth = 0.0f;     ///< hits at a camera-frame depth outside [min, max] do not count
  float max_depth = std::numeric_limits<float>::infinity();
};

/// Per instance id (index = id; entry 0 unused): surface voxels and observed ones.
struct coverage_report {
  std::vector<std::uint64_t> surface, observed;
  std::uint64_t surface_total = 0, observed_total = 0;
  std::uint64_t rays = 0;            ///< rays cast over all poses
  std::uint64_t unmatched_hits = 0;  ///< hits whose voxel is not in the model (expected 0)
  std::uint64_t poses = 0;

  /// observed / surface of instance `id` (0 for an instance without surface voxels).
  [[nodiscard]] double fraction(std::size_t id) const {
    return id < surface.size() && surface[id] ? double(observed[id]) / double(surface[id]) : 0.0;
  }
  /// The scene's: all observed pairs over all surface pairs (0 for an empty scene).
  [[nodiscard]] double total_fraction() const {
    return surface_total ? double(observed_total) / double(surface_total) : 0.0;
  }
};

namespace detail {

/// Writes out[i] = the code of candidate i, or voxel_coder::invalid when it is no exposed
/// surface voxel; its primitive is the last one whose first candidate first[lo] is <= i.
struct write_surface_candidate {
  std::size_t n;
  view<const std::uint64_t> first;
  view<const surface_primitive> prims;
  view<std::uint64_t> out;
  voxel_coder coder;
  const bvh_node* nodes;
  const render_primitive* rprims;
  DISC_HD void operator()(std::size_t i) const {
    std::size_t lo = 0, hi = n;  // the last primitive whose first candidate is <= i
    while (hi - lo > 1) {
      const std::size_t mid = lo + (hi - lo) / 2;
      if (first[mid] <= i)
        lo = mid;
      else
        hi = mid;
    }
    const surface_primitive& p = prims[lo];
    const std::uint64_t j = i - first[lo];
    out[i] = static_cast<shape>(p.kind) == shape::box
                 ? box_candidate(p, j, coder, nodes, rprims)
                 : curved_candidate(p, j, coder, nodes, rprims);
  }
};

/// The sorted unique codes of every exposed surface voxel: candidates (per primitive, see
/// candidate_count) are tested in parallel, each finding its primitive by binary search in the
/// exclusive scan `first` of the candidate counts.
template <class P>
buffer<std::uint64_t, memory_space_t<P>> surface_codes(const P& policy, const voxel_coder& coder,
                                                       view<const surface_primitive> prims,
                                                       view<const std::uint64_t> first,
                                                       std::uint64_t total, const bvh_node* nodes,
                                                       const render_primitive* rprims) {
  buffer<std::uint64_t, memory_space_t<P>> codes(policy, total);
  for_each_index(
      policy, total,
      write_surface_candidate{prims.size(), first, prims, codes.view(), coder, nodes, rprims});
  sort(policy, codes);
  std::size_t m = unique(policy, codes);
  if (m > 0 && to_host(policy, codes.view().subview(m - 1, 1))[0] == voxel_coder::invalid) --m;
  buffer<std::uint64_t, memory_space_t<P>> kept(policy, m);
  if (m > 0) copy(policy, codes.view().first(m), kept.view());
  return kept;
}

struct ray_grid {
  pinhole_camera cam;
  rigid_transform pose;
  int stride;
  std::size_t cols;  ///< sampled columns
  float min_depth, max_depth;
};

/// Casts the ray of sampled pixel i and marks the model entry it hits in `seen`; a lost
/// traversal or a hit outside the model counts in counters[0].
struct observe_ray {
  ray_grid g;
  const bvh_node* nodes;
  const render_primitive* prims;
  std::uint32_t node_count;
  view<unsigned long long> counters;
  voxel_coder coder;
  view<const std::uint64_t> model;
  view<std::uint32_t> seen;
  DISC_HD void operator()(std::size_t i) const {
    const int u = static_cast<int>(i % g.cols) * g.stride,
              v = static_cast<int>(i / g.cols) * g.stride;
    const ray r = pixel_ray(g.cam, g.pose, u, v);
    const hit h = trace(r, nodes, prims, node_count);
    if (h.lost) {
      atomic_fetch_add(counters[0], 1ull);
      return;
    }
    if (h.prim == no_child || h.t < g.min_depth || h.t > g.max_depth) return;
    const render_primitive& p = prims[h.prim];
    voxel_key k;
    if (voxel_of(surface_hit(r, h.t, p), coder.voxel_size, k) != voxel_status::ok) return;
    const std::uint64_t vox = coder.index(k);
    const std::size_t at = vox == voxel_coder::invalid
                               ? model.size()
                               : disc::detail::sorted_find(model, coder.code(vox, p.instance));
    if (at == model.size())
      atomic_fetch_add(counters[0], 1ull);
    else
      atomic_ref<std::uint32_t>(seen[at]).store(1u, memory_order_relaxed);
  }
};

/// Casts the rays of one pose and marks the model entries they hit in `seen`; hits outside the
/// model (and rays whose traversal was lost) are counted in counters[0].
template <class P>
void observe_rays(const P& policy, const ray_grid& g, std::size_t rays, const voxel_coder& coder,
                  const bvh_node* nodes, std::uint32_t node_count, const render_primitive* prims,
                  view<const std::uint64_t> model, view<std::uint32_t> seen,
                  view<unsigned long long> counters) {
  for_each_index(policy, rays,
                 observe_ray{g, nodes, prims, node_count, counters, coder, model, seen});
}

/// Counts model entry i in its instance's surface voxels, and in its observed ones when seen.
struct count_instance_voxel {
  view<const std::uint64_t> model;
  std::uint64_t radix;
  view<unsigned long long> surface, observed;
  view<const std::uint32_t> seen;
  DISC_HD void operator()(std::size_t i) const {
    const auto id = static_cast<std::size_t>(model[i] % radix);
    atomic_fetch_add(surface[id], 1ull);
    if (seen[i]) atomic_fetch_add(observed[id], 1ull);
  }
};

/// Surface and observed voxels per instance.
template <class P>
void count_by_instance(const P& policy, view<const std::uint64_t> model,
                       view<const std::uint32_t> seen, std::uint64_t radix,
                       view<unsigned long long> surface, view<unsigned long long> observed) {
  for_each_index(policy, model.size(), count_instance_voxel{model, radix, surface, observed, seen});
}

}  // namespace detail

/// The full voxel model of a scene and the part of it observed from the poses given so far.
/// Move-only; M is the memory space of the policy that builds and uses it.
template <memory_space M>
class coverage_analysis {
 public:
  /// Builds the model of scene `s`. Throws disc::error for a voxel size that is not finite and
  /// positive, a stride outside [1, 64], a depth range that is not 0 <= min <= max (max may be
  /// infinite), a scene too large for 64-bit codes, or an invalid primitive (see render_scene).
  template <policy_for<M> P>
  coverage_analysis(const P& policy, const scene& s, const coverage_config& config = {})
      : config_(checked(config)), rs_(policy, s), coder_(voxel_coder::of(s, config.voxel_size)) {
    std::vector<detail::surface_primitive> prims;
    std::vector<std::uint64_t> first;
    std::uint64_t total = 0;
    for (std::uint32_t i = 0; i < s.primitives.size(); ++i) {
      const primitive& p = s.primitives[i];
      prims.push_back(
          {p.bounds.min, p.bounds.max, p.instance, i, static_cast<std::uint32_t>(p.kind)});
      first.push_back(total);
      total += detail::candidate_count(prims.back(), config.voxel_size);
    }
    if (total > 0)
      model_ = detail::surface_codes(policy, coder_, to_buffer(policy, prims).view(),
                                     to_buffer(policy, first).view(), total, rs_.nodes().data(),
                                     rs_.primitives().data());
    seen_ = buffer<std::uint32_t, M>(policy, model_.size());
    fill(policy, seen_, 0u);
    counters_ = buffer<unsigned long long, M>(policy, 1);
    fill(policy, counters_, 0ull);
  }

  /// Casts the rays of one pose (camera-to-world, OpenCV axes) and marks what they hit. Throws
  /// disc::error for an invalid camera or a pose that is not finite and rigid.
  template <policy_for<M> P>
  void observe(const P& policy, const pinhole_camera& camera, const Eigen::Matrix4f& pose) {
    constexpr const char* where = "disc::sim::coverage_analysis::observe";
    validate(camera, where);
    const auto st = static_cast<std::size_t>(config_.stride);
    const std::size_t cols = (static_cast<std::size_t>(camera.width) + st - 1) / st,
                      rows = (static_cast<std::size_t>(camera.height) + st - 1) / st;
    const detail::ray_grid g{
        camera,           to_rigid_transform(pose, where), config_.stride, cols, config_.min_depth,
        config_.max_depth};
    ++poses_;
    rays_ += cols * rows;
    if (rs_.primitive_count() == 0) return;
    detail::observe_rays(policy, g, cols * rows, coder_, rs_.nodes().data(),
                         static_cast<std::uint32_t>(rs_.node_count()), rs_.primitives().data(),
                         model_.view(), seen_.view(), counters_.view());
  }

  /// Counts per instance and in all.
  template <policy_for<M> P>
  [[nodiscard]] coverage_report report(const P& policy) const {
    buffer<unsigned long long, M> surface(policy, coder_.radix), observed(policy, coder_.radix);
    fill(policy, surface, 0ull);
    fill(policy, observed, 0ull);
    detail::count_by_instance(policy, model_.view(), seen_.view(), coder_.radix, surface.view(),
                              observed.view());
    coverage_report r;
    for (unsigned long long x : to_host(policy, surface))
      r.surface.push_back(x), r.surface_total += x;
    for (unsigned long long x : to_host(policy, observed))
      r.observed.push_back(x), r.observed_total += x;
    r.rays = rays_;
    r.poses = poses_;
    r.unmatched_hits = to_host(policy, counters_)[0];
    return r;
  }

  /// The model: sorted unique codes of coder() (voxel-major (voxel, instance) pairs).
  [[nodiscard]] view<const std::uint64_t> surface_codes() const { return model_.view(); }
  /// Per model entry: 1 when observed.
  [[nodiscard]] view<const std::uint32_t> observed_flags() const { return seen_.view(); }
  [[nodiscard]] const voxel_coder& coder() const { return coder_; }
  [[nodiscard]] const coverage_config& config() const { return config_; }

 private:
  static coverage_config checked(const coverage_config& c) {
    constexpr const char* where = "disc::sim::coverage_analysis";
    require(std::isfinite(c.voxel_size) && c.voxel_size > 0, where,
            "voxel size must be finite and positive, got " + std::to_string(c.voxel_size));
    require(c.stride >= 1 && c.stride <= 64, where,
            "stride must be in [1, 64], got " + std::to_string(c.stride));
    require(std::isfinite(c.min_depth) && c.min_depth >= 0 && !(c.max_depth < c.min_depth)
                && !std::isnan(c.max_depth),
            where, "the depth range must satisfy 0 <= min_depth <= max_depth");
    return c;
  }

  coverage_config config_;
  render_scene<M> rs_;
  voxel_coder coder_;
  buffer<std::uint64_t, M> model_;
  buffer<std::uint32_t, M> seen_;
  buffer<unsigned long long, M> counters_;
  std::uint64_t rays_ = 0, poses_ = 0;
};

/// The coverage of scene `s` from every pose in `poses` seen by `camera`.
template <execution_policy P>
coverage_report measure_coverage(const P& policy, const scene& s, const pinhole_camera& camera,
                                 const std::vector<Eigen::Matrix4f>& poses,
                                 const coverage_config& config = {}) {
  coverage_analysis<memory_space_t<P>> a(policy, s, config);
  for (const auto& T : poses)
    a.observe(policy, camera, T);
  return a.report(policy);
}

}  // namespace disc::sim

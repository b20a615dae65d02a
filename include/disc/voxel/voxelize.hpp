// disc::voxelize: the occupied voxels of a point set, with counts and centroids.
#pragma once

#include <disc/core/detail/accessible.hpp>
#include <disc/voxel/detail/voxelize_impl.hpp>

#include <limits>
#include <string>

namespace disc {

/// How voxelize finds unique voxels; `automatic` picks the faster one for the backend
/// (docs/benchmarks.md has the measurements behind the choice).
enum class voxelize_method { automatic, sort, hash };

struct voxelize_options {
  /// Also return, for every input point, the index of its voxel (no_voxel for skipped points).
  bool point_voxel = false;
  voxelize_method method = voxelize_method::automatic;
};

/// The result of voxelize, in the policy's memory space. Voxels are sorted by key (x, then y,
/// then z), so both backends and both methods give the same keys and counts in the same order;
/// centroids agree to float rounding.
template <memory_space M>
struct voxel_grid {
  static constexpr std::uint32_t no_voxel = detail::no_voxel;
  buffer<voxel_key, M> keys;             ///< unique occupied voxels, ascending
  buffer<std::uint32_t, M> counts;       ///< points per voxel
  buffer<vec3f, M> centroids;            ///< mean point per voxel
  buffer<std::uint32_t, M> point_voxel;  ///< per input point, if asked for: index into keys
  std::size_t skipped_non_finite = 0;    ///< input points with a NaN or infinite coordinate
  float voxel_size = 0;

  [[nodiscard]] std::size_t size() const noexcept { return keys.size(); }
};

/// The unique voxels of `points` at `voxel_size` (see voxel_key for the grid). Non-finite points
/// are skipped and counted. Throws disc::error for a voxel size that is not positive and finite,
/// more than 2^32 - 2 points, or a finite point whose voxel lies outside the key range (naming the
/// point).
template <execution_policy P, viewable Points>
voxel_grid<memory_space_t<P>> voxelize(const P& policy, Points&& points_arg, float voxel_size,
                                       voxelize_options options = {}) {
  view<const vec3f> points = as_view(points_arg);
  constexpr const char* where = "disc::voxelize";
  require(std::isfinite(voxel_size) && voxel_size > 0, where,
          "voxel size must be positive and finite, got " + std::to_string(voxel_size));
  require(points.size() < std::numeric_limits<std::uint32_t>::max(), where,
          "at most 2^32 - 2 points per call");
  detail::require_accessible(policy, points, where, "points");
  detail::point_census c = detail::census(policy, points, voxel_size);
  if (c.first_out_of_range != ~std::uint64_t(0)) {
    throw error(where, "point " + std::to_string(c.first_out_of_range) +
                           " lies outside the voxel key range (coordinates / voxel size beyond "
                           "[-2^20, 2^20 - 1])");
  }
  const std::size_t valid = points.size() - c.non_finite;
  voxelize_method method = options.method;
  if (method == voxelize_method::automatic) {
    method = is_cuda_policy_v<P> ? voxelize_method::sort : voxelize_method::hash;
  }
  auto out = [&] {
    if (method == voxelize_method::hash) {
      return detail::voxelize_by_hash(policy, points, voxel_size, valid, options.point_voxel);
    }
    if (detail::frame_key_code::fits(c.lo, c.hi)) {
      const detail::frame_key_code code{c.lo, static_cast<std::uint32_t>(c.hi.y - c.lo.y + 1),
                                        static_cast<std::uint32_t>(c.hi.z - c.lo.z + 1)};
      return detail::voxelize_by_sort(policy, points, voxel_size, valid, options.point_voxel, code);
    }
    return detail::voxelize_by_sort(policy, points, voxel_size, valid, options.point_voxel,
                                    detail::full_key_code{});
  }();
  return {std::move(out.keys),        std::move(out.counts), std::move(out.centroids),
          std::move(out.point_voxel), c.non_finite,          voxel_size};
}

}  // namespace disc

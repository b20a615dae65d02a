// disc::sim::voxel_coder: dense indices of the voxels of a scene's bounding grid, combined with
// instance ids into sortable 64-bit (voxel, instance) codes, voxel-major (code = voxel * R +
// instance, R = instances + 1), so one sorted array answers both "which instances own this
// voxel" (a range) and "was this voxel of instance i seen" (one lookup).
#pragma once

#include <disc/core/config.hpp>
#include <disc/core/error.hpp>
#include <disc/sim/scene_types.hpp>
#include <disc/voxel/voxel_key.hpp>

#include <cmath>
#include <cstdint>
#include <limits>

namespace disc::sim {

struct voxel_coder {
  static constexpr std::uint64_t invalid = std::numeric_limits<std::uint64_t>::max();
  float voxel_size = 0;
  std::int32_t x0 = 0, y0 = 0, z0 = 0;   ///< voxel coordinates of the grid's first voxel
  std::uint64_t nx = 0, ny = 0, nz = 0;  ///< 0 for a scene without primitives
  std::uint64_t radix = 1;               ///< instances + 1

  /// The grid of scene `s`'s primitives plus a one-voxel margin at voxel size `size`. Throws
  /// disc::error for a size that is not finite and positive, or a scene too large for 64-bit
  /// codes at this size.
  static voxel_coder of(const scene& s, float size) {
    constexpr const char* where = "disc::sim::voxel_coder::of";
    require(std::isfinite(size) && size > 0, where, "voxel size must be finite and positive");
    aabb<float> b = aabb<float>::empty();
    for (const auto& p : s.primitives)
      b = merge(b, p.bounds);
    voxel_coder c;
    c.voxel_size = size;
    c.radix = s.instances.size() + 1;
    if (!is_valid(b)) return c;
    const auto cell = [&](float v) {
      return std::floor(v / size);
    };
    const float lo[3] = {cell(b.min.x) - 1, cell(b.min.y) - 1, cell(b.min.z) - 1},
                hi[3] = {cell(b.max.x) + 1, cell(b.max.y) + 1, cell(b.max.z) + 1};
    for (int a = 0; a < 3; ++a)
      require(lo[a] >= voxel_key::min_coordinate && hi[a] <= voxel_key::max_coordinate, where,
              "the scene's voxel coordinates leave the voxel_key range at this voxel size");
    c.x0 = static_cast<std::int32_t>(lo[0]);
    c.y0 = static_cast<std::int32_t>(lo[1]);
    c.z0 = static_cast<std::int32_t>(lo[2]);
    c.nx = static_cast<std::uint64_t>(hi[0] - lo[0]) + 1;
    c.ny = static_cast<std::uint64_t>(hi[1] - lo[1]) + 1;
    c.nz = static_cast<std::uint64_t>(hi[2] - lo[2]) + 1;
    const long double codes = static_cast<long double>(c.nx) * c.ny * c.nz * c.radix;
    require(codes < 1.8e19L, where, "the scene is too large for 64-bit codes at this voxel size");
    return c;
  }
  /// The dense index of voxel (x, y, z), or invalid outside the grid.
  DISC_HD std::uint64_t index(std::int64_t x, std::int64_t y, std::int64_t z) const {
    x -= x0, y -= y0, z -= z0;
    if (x < 0 || y < 0 || z < 0) return invalid;
    if (std::uint64_t(x) >= nx || std::uint64_t(y) >= ny || std::uint64_t(z) >= nz) return invalid;
    return (std::uint64_t(x) * ny + std::uint64_t(y)) * nz + std::uint64_t(z);
  }
  DISC_HD std::uint64_t index(voxel_key k) const { return index(k.x(), k.y(), k.z()); }
  DISC_HD std::uint64_t code(std::uint64_t voxel, std::uint32_t instance) const {
    return voxel * radix + instance;
  }
  /// The voxel coordinates of dense index v.
  [[nodiscard]] DISC_HD vec3<std::int32_t> coordinates(std::uint64_t v) const {
    return {x0 + static_cast<std::int32_t>(v / nz / ny),
            y0 + static_cast<std::int32_t>(v / nz % ny), z0 + static_cast<std::int32_t>(v % nz)};
  }
  /// The voxel centre of dense index v.
  [[nodiscard]] vec3f centre(std::uint64_t v) const {
    const auto k = coordinates(v);
    return {(k.x + 0.5f) * voxel_size, (k.y + 0.5f) * voxel_size, (k.z + 0.5f) * voxel_size};
  }
};

}  // namespace disc::sim

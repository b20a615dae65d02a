// disc::voxel_key: three signed voxel coordinates packed into 64 bits.
#pragma once

#include <disc/core/error.hpp>
#include <disc/core/vec.hpp>

#include <array>
#include <cmath>
#include <compare>
#include <cstdint>
#include <string>

namespace disc {

/// A voxel of a grid anchored at the world origin: voxel (x, y, z) of size s covers
/// [x s, (x + 1) s) x [y s, (y + 1) s) x [z s, (z + 1) s), as PCL's VoxelGrid. Coordinates are
/// 21-bit signed integers in [-2^20, 2^20 - 1], stored offset by 2^20 as x:y:z from the high bits
/// down, so ordering keys orders voxels lexicographically by (x, y, z). Bit 63 is always clear,
/// which keeps the all-ones patterns free for hash-table sentinels.
struct voxel_key {
  static constexpr int coordinate_bits = 21;
  static constexpr std::int32_t min_coordinate = -(1 << 20);
  static constexpr std::int32_t max_coordinate = (1 << 20) - 1;

  std::uint64_t bits = 0;

  /// True when all three coordinates are representable.
  DISC_HD static constexpr bool in_range(std::int64_t x, std::int64_t y, std::int64_t z) {
    return x >= min_coordinate && x <= max_coordinate && y >= min_coordinate && y <= max_coordinate
           && z >= min_coordinate && z <= max_coordinate;
  }
  /// Packs coordinates the caller has checked with in_range.
  DISC_HD static constexpr voxel_key pack(std::int32_t x, std::int32_t y, std::int32_t z) {
    constexpr std::uint64_t offset = 1u << 20;
    return {((static_cast<std::uint64_t>(x) + offset) << 42)
            | (((static_cast<std::uint64_t>(y) + offset) & mask) << 21)
            | ((static_cast<std::uint64_t>(z) + offset) & mask)};
  }
  /// Packs coordinates; throws disc::error when one lies outside [-2^20, 2^20 - 1].
  static voxel_key from_coordinates(std::int64_t x, std::int64_t y, std::int64_t z) {
    if (!in_range(x, y, z)) {
      throw error("disc::voxel_key", "coordinates (" + std::to_string(x) + ", " + std::to_string(y)
                                         + ", " + std::to_string(z)
                                         + ") outside [-2^20, 2^20 - 1]");
    }
    return pack(static_cast<std::int32_t>(x), static_cast<std::int32_t>(y),
                static_cast<std::int32_t>(z));
  }

  DISC_HD constexpr std::int32_t x() const { return unpack(bits >> 42); }
  DISC_HD constexpr std::int32_t y() const { return unpack(bits >> 21); }
  DISC_HD constexpr std::int32_t z() const { return unpack(bits); }
  DISC_HD constexpr vec3<std::int32_t> coordinates() const { return {x(), y(), z()}; }

  /// The voxel's minimum corner and centre in world units.
  DISC_HD constexpr vec3f corner(float voxel_size) const {
    return {x() * voxel_size, y() * voxel_size, z() * voxel_size};
  }
  DISC_HD constexpr vec3f centre(float voxel_size) const {
    return {(x() + 0.5f) * voxel_size, (y() + 0.5f) * voxel_size, (z() + 0.5f) * voxel_size};
  }

  /// The key offset by (dx, dy, dz); false (and `out` untouched) when that leaves the range.
  DISC_HD constexpr bool offset(int dx, int dy, int dz, voxel_key& out) const {
    std::int64_t nx = std::int64_t{x()} + dx, ny = std::int64_t{y()} + dy,
                 nz = std::int64_t{z()} + dz;
    if (!in_range(nx, ny, nz)) return false;
    out = pack(static_cast<std::int32_t>(nx), static_cast<std::int32_t>(ny),
               static_cast<std::int32_t>(nz));
    return true;
  }

  friend constexpr bool operator==(voxel_key a, voxel_key b) = default;
  friend constexpr auto operator<=>(voxel_key a, voxel_key b) { return a.bits <=> b.bits; }
  // Spelled out so that kernels (binary searches over sorted keys) need no std::strong_ordering.
  DISC_HD friend constexpr bool operator<(voxel_key a, voxel_key b) { return a.bits < b.bits; }

 private:
  static constexpr std::uint64_t mask = (std::uint64_t{1} << 21) - 1;
  DISC_HD static constexpr std::int32_t unpack(std::uint64_t field) {
    return static_cast<std::int32_t>(field & mask) - (1 << 20);
  }
};

/// Why a point has no voxel.
enum class voxel_status : std::uint8_t { ok, non_finite, out_of_range };

/// The voxel of point p for voxel size s: floor(p / s) per axis (IEEE division, so both backends
/// agree bit for bit).
DISC_HD inline voxel_status voxel_of(vec3f p, float voxel_size, voxel_key& out) {
  if (!is_finite(p)) return voxel_status::non_finite;
  const float fx = std::floor(p.x / voxel_size), fy = std::floor(p.y / voxel_size),
              fz = std::floor(p.z / voxel_size);
  // Compare as floats first: a huge value must not overflow the integer conversion.
  constexpr float lo = voxel_key::min_coordinate, hi = voxel_key::max_coordinate;
  if (!(fx >= lo && fx <= hi && fy >= lo && fy <= hi && fz >= lo && fz <= hi)) {
    return voxel_status::out_of_range;
  }
  out = voxel_key::pack(static_cast<std::int32_t>(fx), static_cast<std::int32_t>(fy),
                        static_cast<std::int32_t>(fz));
  return voxel_status::ok;
}

/// The i-th neighbour offset, i in [0, 26): the 6 face neighbours come first, then the 12 edge
/// and the 8 corner ones, so i < 6, i < 18 and i < 26 are the 6-, 18- and 26-neighbourhoods.
/// Computed rather than tabled so that kernels need no constant memory.
DISC_HD constexpr vec3<std::int32_t> neighbour_offset(int i) {
  int n = 0;
  for (int ring = 1; ring <= 3; ++ring)  // number of non-zero components
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz)
          if ((dx != 0) + (dy != 0) + (dz != 0) == ring && n++ == i) return {dx, dy, dz};
  return {0, 0, 0};
}

}  // namespace disc

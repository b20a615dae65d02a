// Map files as earlier versions of save_map wrote them, made from a current one, for the tests
// that older files still load: version 2 had no hit counts, version 1 no colour bank either.
#pragma once

#include <disc/map/serialize.hpp>

#include <cstdint>
#include <cstring>
#include <vector>

namespace map_old_formats {

/// `bytes` (a version 3 file) rewritten as `version` (1 or 2) would have written the same map.
inline std::vector<char> as_version(std::vector<char> bytes, std::uint32_t version) {
  constexpr std::size_t header = 52, ids_at = 28, voxels_at = 36, version_at = 8;
  std::uint64_t ids = 0, voxels = 0;
  std::memcpy(&ids, bytes.data() + ids_at, 8);
  std::memcpy(&voxels, bytes.data() + voxels_at, 8);
  bytes.resize(bytes.size() - 8);                          // the hash
  if (version < 2) bytes.resize(bytes.size() - ids * 24);  // colour: 3 + quality, weight, count
  const auto hits = bytes.begin() + static_cast<std::ptrdiff_t>(header + ids * 52 + voxels * 8);
  bytes.erase(hits, hits + static_cast<std::ptrdiff_t>(voxels * 2));
  std::memcpy(bytes.data() + version_at, &version, 4);
  const std::uint64_t hash = disc::detail::fnv1a(bytes, bytes.size());
  const char* hp = reinterpret_cast<const char*>(&hash);
  bytes.insert(bytes.end(), hp, hp + 8);
  return bytes;
}

}  // namespace map_old_formats

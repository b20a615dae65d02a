// Saving and loading an instance map in disc's versioned binary format, and PLY export of its
// voxels coloured by instance, label or score.
//
// Format (little-endian; docs/api/map.md): "DISCMAP\0", u32 version (3), u32 byte-order mark
// 0x01020304, f32 voxel size, u32 DINO and CLIP channels, u64 ids, u64 voxels, u64 frames; then
// the records (instance_record, 52 bytes each, voxel ranges rewritten for a compact heap), the
// voxel keys (u64 each), their hit counts (u16 each; versions 1 and 2 have none and load with 1
// per voxel), and per bank (DINO, CLIP, then colour with C = 3; version 1 files end after CLIP
// and load with no colour) features f32 ids x C, quality f32, weight f32 and count u32 per id;
// last a u64 FNV-1a hash of every byte before it. A file is read whole and checked (sizes, hash,
// record ranges, hits) before anything is built, so a truncated or corrupt file is rejected,
// never half-loaded. save writes a temporary file and renames it over the target, so an
// interrupted save leaves the previous file intact.
#pragma once

#include <disc/io/detail/atomic_write.hpp>
#include <disc/io/point_cloud.hpp>
#include <disc/map/instance_map.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace disc {

inline constexpr std::uint32_t map_format_version = 3;

namespace detail {

inline constexpr char map_magic[8] = {'D', 'I', 'S', 'C', 'M', 'A', 'P', '\0'};
static_assert(sizeof(instance_record) == 52, "the file format fixes instance_record's layout");

inline std::uint64_t fnv1a(const std::vector<char>& bytes, std::size_t n) {
  std::uint64_t h = 1469598103934665603ull;
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(bytes[i]);
    h *= 1099511628211ull;
  }
  return h;
}

/// Appends the bytes of trivially copyable values.
struct byte_writer {
  std::vector<char> bytes;
  template <class T>
  void put(const T& v) {
    const char* p = reinterpret_cast<const char*>(&v);
    bytes.insert(bytes.end(), p, p + sizeof(T));
  }
  template <class T>
  void put(const std::vector<T>& v) {
    const char* p = reinterpret_cast<const char*>(v.data());
    bytes.insert(bytes.end(), p, p + v.size() * sizeof(T));
  }
};

/// Reads trivially copyable values, failing with the file name when the bytes run out.
struct byte_reader {
  const std::vector<char>& bytes;
  std::size_t pos = 0;
  std::string file;
  void need(std::size_t n) const {
    require(n <= bytes.size() - pos, "disc::load_map",
            file + ": truncated (needs " + std::to_string(pos + n) + " bytes before the hash)");
  }
  template <class T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, bytes.data() + pos, sizeof(T));
    pos += sizeof(T);
    return v;
  }
  template <class T>
  std::vector<T> get(std::size_t n) {
    require(n <= (bytes.size() - pos) / sizeof(T), "disc::load_map", file + ": truncated");
    std::vector<T> v(n);
    if (n > 0) std::memcpy(v.data(), bytes.data() + pos, n * sizeof(T));  // data() may be null
    pos += n * sizeof(T);
    return v;
  }
};

/// Throws unless the alive records' voxel ranges are disjoint, as save_map writes them, so that
/// no voxel is checked (or counted in the map) twice.
inline void check_disjoint_voxels(const std::vector<instance_record>& rec,
                                  const std::string& file) {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> ranges;  // (first voxel, id)
  for (std::size_t i = 0; i < rec.size(); ++i)
    if (rec[i].alive && rec[i].voxel_count > 0)
      ranges.emplace_back(rec[i].voxel_begin, static_cast<std::uint32_t>(i));
  std::sort(ranges.begin(), ranges.end());
  for (std::size_t k = 1; k < ranges.size(); ++k) {
    const instance_record& before = rec[ranges[k - 1].second];
    require(std::uint64_t{before.voxel_begin} + before.voxel_count <= ranges[k].first,
            "disc::load_map",
            file + ": records " + std::to_string(ranges[k - 1].second) + " and "
                + std::to_string(ranges[k].second) + " share voxels");
  }
}

/// Throws unless alive record i's voxels are keys in strictly ascending order and its box is the
/// union of their cubes, each face within a quarter voxel (the backends may round the products
/// differently); one without voxels must have no box. The overlap's searches rely on both, and
/// a box far from its voxels would overflow their voxel coordinates.
inline void check_record_voxels(const std::vector<instance_record>& rec, std::size_t i,
                                const std::vector<std::uint64_t>& keys, float size,
                                const std::string& file) {
  const instance_record& x = rec[i];
  if (!x.alive) return;
  const std::string what = file + ": record " + std::to_string(i);
  if (x.voxel_count == 0) {
    require(!is_valid(x.box), "disc::load_map", what + " has a box but no voxels");
    return;
  }
  constexpr auto top = std::numeric_limits<std::int64_t>::max();
  std::int64_t lo[3] = {top, top, top}, hi[3] = {-top, -top, -top};
  for (std::uint32_t k = 0; k < x.voxel_count; ++k) {
    const std::uint64_t b = keys[x.voxel_begin + k];
    require(b >> 63 == 0 && (k == 0 || keys[x.voxel_begin + k - 1] < b), "disc::load_map",
            what + ": voxel " + std::to_string(k) + " is not a key above the previous one");
    const auto c = voxel_key{b}.coordinates();
    const std::int64_t v[3] = {c.x, c.y, c.z};
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], v[a]);
      hi[a] = std::max(hi[a], v[a] + 1);
    }
  }
  const float mn[3] = {x.box.min.x, x.box.min.y, x.box.min.z};
  const float mx[3] = {x.box.max.x, x.box.max.y, x.box.max.z};
  const auto near = [&](float face, std::int64_t k) {
    return std::isfinite(face) && std::abs(double{face} / size - static_cast<double>(k)) <= 0.25;
  };
  for (int a = 0; a < 3; ++a)
    require(near(mn[a], lo[a]) && near(mx[a], hi[a]), "disc::load_map",
            what + ": its box is not the union of its voxels' cubes");
}

/// Writes a bank's n rows; rows it lacks (a colour bank a custom mapper never filled) are
/// written as zeros with weight 0, i.e. never observed.
template <class P, class M>
void put_bank(const P& policy, byte_writer& w, const feature_bank<M>& b, std::size_t n) {
  auto f = to_host(policy, b.features());
  auto q = to_host(policy, b.quality()), wt = to_host(policy, b.weight());
  auto k = to_host(policy, b.counts());
  f.resize(n * b.channels(), 0.0f);
  q.resize(n, 0.0f);
  wt.resize(n, 0.0f);
  k.resize(n, 0u);
  w.put(f);
  w.put(q);
  w.put(wt);
  w.put(k);
}

template <class P, class M>
feature_bank<M> get_bank(const P& policy, byte_reader& r, std::size_t n, std::uint32_t c) {
  const auto f = r.get<float>(n * c);
  const auto q = r.get<float>(n);
  const auto w = r.get<float>(n);
  const auto k = r.get<std::uint32_t>(n);
  feature_bank<M> bank(policy, c);
  bank.append(policy, to_buffer(policy, f), to_buffer(policy, q));
  bank.assign_states(policy, to_buffer(policy, w), to_buffer(policy, k));
  return bank;
}

}  // namespace detail

/// Writes `map` (and the frame counter) to `file`. Throws disc::error when the file cannot be
/// written; the previous file stays intact.
template <execution_policy P, class M = memory_space_t<P>>
void save_map(const P& policy, const instance_map<M>& map, std::uint32_t frames,
              const std::filesystem::path& file) {
  constexpr const char* where = "disc::save_map";
  auto rec = to_host(policy, map.records());
  const auto heap = to_host(policy, map.heap());
  const auto heap_hits = to_host(policy, map.hits());
  std::vector<std::uint64_t> keys;
  std::vector<std::uint16_t> hits;
  for (auto& r : rec) {
    if (!r.alive) r.voxel_count = 0;
    const std::uint32_t begin = r.voxel_begin;
    r.voxel_begin = static_cast<std::uint32_t>(keys.size());
    for (std::uint32_t k = 0; k < r.voxel_count; ++k) {
      keys.push_back(heap[begin + k].bits);
      hits.push_back(heap_hits[begin + k]);
    }
  }
  detail::byte_writer w;
  w.bytes.reserve(64 + rec.size() * sizeof(instance_record) + keys.size() * 10);
  for (char c : detail::map_magic)
    w.bytes.push_back(c);
  w.put(map_format_version);
  w.put(std::uint32_t{0x01020304});
  w.put(map.voxel_size());
  w.put(map.dino().channels());
  w.put(map.clip().channels());
  w.put(std::uint64_t{rec.size()});
  w.put(std::uint64_t{keys.size()});
  w.put(std::uint64_t{frames});
  w.put(rec);
  w.put(keys);
  w.put(hits);
  detail::put_bank(policy, w, map.dino(), rec.size());
  detail::put_bank(policy, w, map.clip(), rec.size());
  detail::put_bank(policy, w, map.colour(), rec.size());
  w.put(detail::fnv1a(w.bytes, w.bytes.size()));
  io::detail::write_atomically(file, where, [&](std::ofstream& out) {
    out.write(w.bytes.data(), static_cast<std::streamsize>(w.bytes.size()));
  });
}

/// A map read back by load_map.
template <memory_space M>
struct loaded_map {
  instance_map<M> map;
  std::uint32_t frames = 0;
};

/// Reads a map written by save_map. Throws disc::error naming the file and the problem for a
/// missing file, wrong magic, version or byte order, a truncated file, a hash mismatch or
/// inconsistent contents.
template <execution_policy P, class M = memory_space_t<P>>
loaded_map<M> load_map(const P& policy, const std::filesystem::path& file) {
  constexpr const char* where = "disc::load_map";
  std::ifstream in(file, std::ios::binary);
  require(static_cast<bool>(in), where, "cannot open " + file.string());
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), {});
  const std::string name = file.string();
  require(bytes.size() >= 8 + 8 && std::memcmp(bytes.data(), detail::map_magic, 8) == 0, where,
          name + ": not a disc map (bad magic)");
  std::uint64_t stored = 0;
  std::memcpy(&stored, bytes.data() + bytes.size() - 8, 8);
  detail::byte_reader r{bytes, 8, name};
  const auto version = r.get<std::uint32_t>();
  require(version >= 1 && version <= map_format_version, where,
          name + ": format version " + std::to_string(version) + " is not supported (this disc "
              "reads versions 1 to " + std::to_string(map_format_version) + ")");
  require(r.get<std::uint32_t>() == 0x01020304u, where, name + ": written with another byte order");
  require(detail::fnv1a(bytes, bytes.size() - 8) == stored, where,
          name + ": checksum mismatch (the file is corrupt or truncated)");
  const auto voxel_size = r.get<float>();
  const auto dc = r.get<std::uint32_t>(), cc = r.get<std::uint32_t>();
  const auto n = r.get<std::uint64_t>(), v = r.get<std::uint64_t>(),
             frames = r.get<std::uint64_t>();
  require(dc > 0 && cc > 0 && n < instance_record::none && v < instance_record::none
              && frames <= 0xffffffffu && std::isfinite(voxel_size) && voxel_size > 0,
          where, name + ": inconsistent header");
  const auto rec = r.get<instance_record>(n);
  const auto keys = r.get<std::uint64_t>(v);
  const auto hits = version >= 3 ? r.get<std::uint16_t>(v) : std::vector<std::uint16_t>(v, 1);
  for (std::size_t i = 0; i < hits.size(); ++i)
    require(hits[i] > 0, where, name + ": voxel " + std::to_string(i) + " has no hits");
  std::size_t alive = 0, live = 0;
  for (std::size_t i = 0; i < rec.size(); ++i) {
    const auto& x = rec[i];
    require(std::uint64_t{x.voxel_begin} + x.voxel_count <= v && (x.alive == 0 || x.alive == 1)
                && (x.parent == instance_record::none || x.parent < n),
            where, name + ": record " + std::to_string(i) + " is inconsistent");
    alive += x.alive;
    live += x.alive ? x.voxel_count : 0;
  }
  detail::check_disjoint_voxels(rec, name);
  for (std::size_t i = 0; i < rec.size(); ++i)
    detail::check_record_voxels(rec, i, keys, voxel_size, name);
  loaded_map<M> out{instance_map<M>(policy, voxel_size, dc, cc),
                    static_cast<std::uint32_t>(frames)};
  out.map.dino_storage() = detail::get_bank<P, M>(policy, r, n, dc);
  out.map.clip_storage() = detail::get_bank<P, M>(policy, r, n, cc);
  if (version >= 2) {
    out.map.colour_storage() = detail::get_bank<P, M>(policy, r, n, 3);
  } else {  // no colour observed: black with weight 0
    out.map.colour_storage().append(policy, to_buffer(policy, std::vector<float>(n * 3, 0.0f)),
                                    to_buffer(policy, std::vector<float>(n, 0.0f)));
  }
  require(r.pos + 8 == bytes.size(), where, name + ": trailing bytes after the banks");
  out.map.reserve_more(policy, n, v);
  copy(policy, to_buffer(policy, rec), out.map.records_storage().first(n));
  std::vector<voxel_key> vk(keys.size());
  for (std::size_t i = 0; i < keys.size(); ++i) {
    require(keys[i] >> 63 == 0, where, name + ": voxel " + std::to_string(i) + " is not a key");
    vk[i] = voxel_key{keys[i]};
  }
  copy(policy, to_buffer(policy, vk), out.map.heap_storage().first(v));
  copy(policy, to_buffer(policy, hits), out.map.hits_storage().first(v));
  out.map.commit(n, v, alive, live);
  return out;
}

/// How export_map_ply colours the voxels.
enum class map_colouring {
  instance,  ///< a random colour per instance id (a fixed hash, so runs agree)
  label,     ///< a colour per class index (labels: one per id)
  score,     ///< blue (low) to red (high) over [min, max] of the alive ids' scores
  observed   ///< the instance's mean observed colour (black where no colour was seen)
};

namespace detail {

inline std::array<std::uint32_t, 3> hash_colour(std::uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return {64 + (x & 0xbf), 64 + ((x >> 8) & 0xbf), 64 + ((x >> 16) & 0xbf)};
}

}  // namespace detail

/// Writes one point per (alive instance, voxel) at the voxel centre with int columns `instance`
/// (and `label` for map_colouring::label) and uint `red`, `green`, `blue` (0-255). `values`
/// holds one label (uint32, as float-free ids) or score per id for the label and score modes.
/// Throws disc::error when `values` does not hold one entry per id or the file cannot be
/// written.
template <execution_policy P, class M = memory_space_t<P>>
void export_map_ply(const P& policy, const instance_map<M>& map, const std::filesystem::path& file,
                    map_colouring mode = map_colouring::instance,
                    std::span<const float> values = {}) {
  constexpr const char* where = "disc::export_map_ply";
  const bool needs_values = mode == map_colouring::label || mode == map_colouring::score;
  require(!needs_values || values.size() == map.size(), where,
          "values has " + std::to_string(values.size()) + " entries for "
              + std::to_string(map.size()) + " ids");
  const auto rec = to_host(policy, map.records());
  const auto heap = to_host(policy, map.heap());
  const auto observed = to_host(policy, map.colour().features());
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  for (std::size_t i = 0; i < rec.size(); ++i)
    if (rec[i].alive && mode == map_colouring::score && std::isfinite(values[i])) {
      lo = std::min(lo, values[i]);
      hi = std::max(hi, values[i]);
    }
  std::vector<vec3f> pts;
  std::vector<std::int32_t> inst, label;
  std::vector<std::uint32_t> red, green, blue;
  const float s = map.voxel_size();
  for (std::uint32_t i = 0; i < rec.size(); ++i) {
    if (!rec[i].alive) continue;
    std::array<std::uint32_t, 3> c = detail::hash_colour(i);
    if (mode == map_colouring::label)
      c = detail::hash_colour(static_cast<std::uint32_t>(values[i]) * 2654435761u + 1);
    if (mode == map_colouring::score) {
      const float t = hi > lo && std::isfinite(values[i]) ? (values[i] - lo) / (hi - lo) : 0.0f;
      c = {static_cast<std::uint32_t>(255 * t), 0, static_cast<std::uint32_t>(255 * (1 - t))};
    }
    if (mode == map_colouring::observed && std::size_t{i} * 3 + 2 < observed.size())
      for (std::size_t k = 0; k < 3; ++k)
        c[k] = static_cast<std::uint32_t>(std::lround(255.0f * observed[std::size_t{i} * 3 + k]));
    for (std::uint32_t k = 0; k < rec[i].voxel_count; ++k) {
      pts.push_back(heap[rec[i].voxel_begin + k].centre(s));
      inst.push_back(static_cast<std::int32_t>(i));
      if (mode == map_colouring::label) label.push_back(static_cast<std::int32_t>(values[i]));
      red.push_back(c[0]);
      green.push_back(c[1]);
      blue.push_back(c[2]);
    }
  }
  const io::ply_column i_col("instance", std::span<const std::int32_t>(inst)),
      l_col("label", std::span<const std::int32_t>(label)),
      r_col("red", std::span<const std::uint32_t>(red)),
      g_col("green", std::span<const std::uint32_t>(green)),
      b_col("blue", std::span<const std::uint32_t>(blue));
  const std::vector<io::ply_column> cols =
      mode == map_colouring::label ? std::vector<io::ply_column>{i_col, l_col, r_col, g_col, b_col}
                                   : std::vector<io::ply_column>{i_col, r_col, g_col, b_col};
  io::write_ply(file, pts, cols);
}

}  // namespace disc

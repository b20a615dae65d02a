// Per-voxel hit counts against brute force: over seeded random frames of separated boxes (masks
// split into random strips, so instances form, associate and merge), every voxel's hits equal a
// host recount of the segments each instance absorbed (the front end run again on each frame,
// segments tied to the one instance that holds them); finalize's pruning of weakly observed
// voxels against a recount of its merges; saturation and an instance with no voxel left on a
// map built by hand; hits through save and load, old files included.
#include "old_formats.hpp"
#include "scene_support.hpp"

#include <disc/map/serialize.hpp>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <vector>

namespace map_hits_test {
using namespace map_scene_test;
using counts = std::map<std::uint64_t, std::uint32_t>;  ///< voxel -> hits

inline const std::vector<box_object>& separated_boxes() {
  static const std::vector<box_object> b{{{-0.9f, -0.2f, 0.0f}, {-0.45f, 0.2f, 0.4f}, 1},
                                         {{-0.15f, -0.2f, 0.0f}, {0.2f, 0.2f, 0.5f}, 2},
                                         {{0.5f, -0.2f, 0.0f}, {0.9f, 0.2f, 0.3f}, 3}};
  return b;
}

/// The next frame of a seeded sequence: a random view of the boxes, each box one mask or 2-3
/// vertical strips, mask numbers shuffled.
template <class P>
frame_data<P> random_frame(const P& policy, std::mt19937& rng) {
  static const feature_model dino(51, 3), clip(52, 3);
  std::uniform_real_distribution<float> angle(-0.7f, 0.7f), radius(1.9f, 2.5f), height(0.6f, 1.3f);
  const float a = angle(rng), r = radius(rng);
  const auto pose = look_at({r * std::sin(a), -r * std::cos(a), height(rng)}, {0, 0, 0.2f});
  const auto seen = render(separated_boxes(), pose);
  std::vector<int> umin(4, W), umax(4, -1), strips(4, 1);
  for (std::size_t i = 0; i < seen.object.size(); ++i) {
    const auto id = static_cast<std::size_t>(seen.object[i]);
    umin[id] = std::min(umin[id], static_cast<int>(i % W));
    umax[id] = std::max(umax[id], static_cast<int>(i % W));
  }
  std::vector<int> first(4, 0), label;
  for (std::size_t id = 1; id <= 3; ++id) {
    strips[id] = static_cast<int>(rng() % 3) + 1;
    first[id] = static_cast<int>(label.size());
    for (int s = 0; s < strips[id]; ++s)
      label.push_back(static_cast<int>(label.size()) + 1);
  }
  std::shuffle(label.begin(), label.end(), rng);
  const auto masks = static_cast<std::uint32_t>(label.size());
  return make_frame(
      policy, separated_boxes(), pose, dino, clip, masks,
      [=](int id, int u, int) {
        const auto k = static_cast<std::size_t>(id);
        const int s = (u - umin[k]) * strips[k] / (umax[k] - umin[k] + 1);
        return label[static_cast<std::size_t>(first[k] + s)];
      },
      rng());
}

/// The sorted voxel sets of the segments the mapper integrates from `f` (its front end, run
/// again: it is deterministic).
template <class P>
std::vector<std::vector<std::uint64_t>> segments_of(const P& policy, const frame_data<P>& f,
                                                    const disc::mapper_config& cfg) {
  const auto in = f.input();
  const auto fe =
      disc::run_frontend(policy, in.camera, in.depth, in.camera_to_world, in.masks, cfg.frontend);
  const auto off = disc::to_host(policy, fe.voxels.offsets);
  const auto keys = disc::to_host(policy, fe.voxels.keys);
  std::vector<std::vector<std::uint64_t>> out;
  for (std::size_t s = 0; s < fe.voxels.segment_count; ++s) {
    if (off[s + 1] - off[s] < std::max(cfg.min_segment_voxels, 1u)) continue;
    std::vector<std::uint64_t> v;
    for (std::uint32_t k = off[s]; k < off[s + 1]; ++k)
      v.push_back(keys[k].bits);
    std::sort(v.begin(), v.end());
    REQUIRE(std::adjacent_find(v.begin(), v.end()) == v.end());  // a voxel counts once
    out.push_back(std::move(v));
  }
  return out;
}

/// Per alive id: its voxels and their hits.
template <class P, class Map>
std::map<std::uint32_t, counts> hits_by_id(const P& policy, const Map& map) {
  std::map<std::uint32_t, counts> out;
  for (const auto id : disc::to_host(policy, map.alive_ids(policy))) {
    const auto v = map.voxels_of(policy, id);
    const auto h = map.hits_of(policy, id);
    REQUIRE(h.size() == v.size());
    auto& c = out[id];
    for (std::size_t k = 0; k < v.size(); ++k)
      c[v[k].bits] = h[k];
  }
  return out;
}

/// The reference after a frame: every instance's counts go to the alive instance it resolves to,
/// and each segment adds one to every voxel of the one alive instance that holds all of them.
template <class P, class Map>
std::map<std::uint32_t, counts> recount(const P& policy, const Map& map,
                                        const std::map<std::uint32_t, counts>& before,
                                        const std::vector<std::vector<std::uint64_t>>& segments) {
  std::map<std::uint32_t, counts> out;
  for (const auto& [id, c] : before) {
    auto& to = out[map.resolve(policy, id)];
    for (const auto& [k, h] : c)
      to[k] += h;
  }
  const auto now = hits_by_id(policy, map);
  for (const auto& s : segments) {
    std::vector<std::uint32_t> holders;
    for (const auto& [id, c] : now)
      if (std::all_of(s.begin(), s.end(), [&](std::uint64_t k) { return c.count(k) > 0; }))
        holders.push_back(id);
    REQUIRE(holders.size() == 1);
    for (const auto k : s)
      ++out[holders[0]][k];
  }
  return out;
}

inline disc::aabb<float> cubes_of(const std::vector<std::uint64_t>& keys, float s) {
  disc::aabb<float> b = disc::aabb<float>::empty();
  for (const auto k : keys) {
    const disc::vec3f lo = disc::voxel_key{k}.corner(s);
    b = disc::merge(b, disc::aabb<float>{lo, lo + disc::vec3f{s, s, s}});
  }
  return b;
}

inline bool same_box(const disc::aabb<float>& a, const disc::aabb<float>& b) {
  return a.min.x == b.min.x && a.min.y == b.min.y && a.min.z == b.min.z && a.max.x == b.max.x
         && a.max.y == b.max.y && a.max.z == b.max.z;
}

/// A map built through the storage interface: per instance its voxels, hits, observations and
/// DINO direction (one of `channels` unit axes).
struct hand_instance {
  std::vector<disc::voxel_key> voxels;
  std::vector<std::uint16_t> hits;
  std::uint32_t observations;
  std::uint32_t axis;
};

template <class P>
disc::instance_map<disc::memory_space_t<P>> hand_map(const P& policy, float s,
                                                     const std::vector<hand_instance>& inst) {
  disc::instance_map<disc::memory_space_t<P>> m(policy, s, channels, channels);
  std::vector<disc::instance_record> rec;
  std::vector<disc::voxel_key> heap;
  std::vector<std::uint16_t> hits;
  std::vector<float> rows, quality;
  for (const auto& x : inst) {
    disc::instance_record r;
    r.voxel_begin = static_cast<std::uint32_t>(heap.size());
    r.voxel_count = static_cast<std::uint32_t>(x.voxels.size());
    std::vector<std::uint64_t> bits;
    for (const auto k : x.voxels)
      bits.push_back(k.bits);
    r.box = cubes_of(bits, s);
    r.observations = x.observations;
    r.parent = static_cast<std::uint32_t>(rec.size());
    r.alive = 1;
    rec.push_back(r);
    heap.insert(heap.end(), x.voxels.begin(), x.voxels.end());
    hits.insert(hits.end(), x.hits.begin(), x.hits.end());
    for (std::uint32_t c = 0; c < channels; ++c)
      rows.push_back(c == x.axis ? 1.0f : 0.0f);
    quality.push_back(1.0f);
  }
  m.reserve_more(policy, rec.size(), heap.size());
  disc::copy(policy, disc::to_buffer(policy, rec), m.records_storage().first(rec.size()));
  disc::copy(policy, disc::to_buffer(policy, heap), m.heap_storage().first(heap.size()));
  disc::copy(policy, disc::to_buffer(policy, hits), m.hits_storage().first(hits.size()));
  m.dino_storage().append(policy, disc::to_buffer(policy, rows), disc::to_buffer(policy, quality));
  m.clip_storage().append(policy, disc::to_buffer(policy, rows), disc::to_buffer(policy, quality));
  m.commit(rec.size(), heap.size(), rec.size(), heap.size());
  return m;
}

/// n voxels in a row from (x, y, z).
inline std::vector<disc::voxel_key> row_of(int x, int y, int z, int n) {
  std::vector<disc::voxel_key> v;
  for (int i = 0; i < n; ++i)
    v.push_back(disc::voxel_key::pack(x + i, y, z));
  return v;
}

inline std::vector<char> read_bytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

inline void write_bytes(const std::filesystem::path& file, const std::vector<char>& b) {
  std::ofstream(file, std::ios::binary).write(b.data(), static_cast<std::streamsize>(b.size()));
}

}  // namespace map_hits_test

TEMPLATE_TEST_CASE("every voxel's hits count the segments its instance absorbed", "[map][hits]",
                   DISC_TEST_POLICIES) {
  using namespace map_hits_test;
  const auto policy = disc_test::make_policy<TestType>();
  const auto cfg = small_config();
  disc::mapper<TestType> m(policy, cfg, channels, channels);
  std::mt19937 rng(2027);
  std::map<std::uint32_t, counts> reference;
  std::size_t merged = 0, associated = 0;
  for (int frame = 0; frame < 14; ++frame) {
    const auto f = random_frame(policy, rng);
    const auto segments = segments_of(policy, f, cfg);
    const auto st = m.integrate(f.input());
    INFO("frame " << frame << ": " << describe(st));
    REQUIRE(st.segments_used == segments.size());
    merged += st.merged;
    associated += st.associated;
    reference = recount(policy, m.map(), reference, segments);
    REQUIRE(hits_by_id(policy, m.map()) == reference);
  }
  REQUIRE(merged > 0);  // sums over merged instances were checked
  REQUIRE(associated > 10);
  std::uint32_t most = 0;
  for (const auto& [id, c] : reference)
    for (const auto& [k, h] : c)
      most = std::max(most, h);
  REQUIRE(most >= 5);
}

TEMPLATE_TEST_CASE("finalize prunes exactly the voxels below min_voxel_hits", "[map][hits]",
                   DISC_TEST_POLICIES) {
  using namespace map_hits_test;
  const auto policy = disc_test::make_policy<TestType>();
  std::size_t pruned = 0, kept = 0;
  for (const std::uint16_t t : {1, 2, 3, 5}) {
    auto cfg = small_config();
    cfg.min_voxel_hits = t;
    cfg.min_voxels = 1;
    cfg.final_overlap = 0.05f;  // merges in finalize too, so that their sums are pruned
    disc::mapper<TestType> m(policy, cfg, channels, channels);
    std::mt19937 rng(99);
    for (int frame = 0; frame < 8; ++frame)
      m.integrate(random_frame(policy, rng).input());
    const auto before = hits_by_id(policy, m.map());
    std::map<std::uint32_t, std::uint32_t> observations;
    for (const auto& [id, c] : before)
      observations[id] = m.map().record(policy, id).observations;
    const auto st = m.finalize();
    // Each old instance's group: its survivor (itself when it survived or was dropped).
    std::map<std::uint32_t, counts> merged;
    std::map<std::uint32_t, std::uint32_t> obs;
    for (const auto& [id, c] : before) {
      const auto r = m.map().record(policy, id);
      const std::uint32_t g = r.parent == disc::instance_record::none ? id : r.parent;
      obs[g] += observations[id];
      for (const auto& [k, h] : c)
        merged[g][k] = std::min<std::uint32_t>(merged[g][k] + h, 65535);
    }
    std::size_t removed = 0;
    for (const auto& [g, c] : merged) {
      std::vector<std::uint64_t> keys;
      std::vector<std::uint16_t> hits;
      for (const auto& [k, h] : c)
        if (obs[g] < t || h >= t) {
          keys.push_back(k);
          hits.push_back(static_cast<std::uint16_t>(h));
        }
      removed += c.size() - keys.size();
      const auto r = m.map().record(policy, g);
      CAPTURE(t, g, c.size(), keys.size(), obs[g]);
      REQUIRE(static_cast<bool>(r.alive) == !keys.empty());
      if (keys.empty()) continue;
      std::vector<std::uint64_t> got;
      for (const auto k : m.map().voxels_of(policy, g))
        got.push_back(k.bits);
      REQUIRE(got == keys);
      REQUIRE(m.map().hits_of(policy, g) == hits);
      REQUIRE(same_box(r.box, cubes_of(keys, m.map().voxel_size())));
      REQUIRE(r.observations == obs[g]);
      kept += keys.size();
    }
    REQUIRE(st.pruned_voxels == removed);
    REQUIRE(st.instances == m.map().alive_count());
    if (t == 1) REQUIRE(removed == 0);
    pruned += removed;
    // Integration goes on over the pruned map, and the broad phase sees the new boxes.
    m.integrate(random_frame(policy, rng).input());
  }
  REQUIRE(pruned > 100);
  REQUIRE(kept > 1000);
}

TEMPLATE_TEST_CASE("hits saturate at 65535; an instance with no strong voxel is dropped",
                   "[map][hits]", DISC_TEST_POLICIES) {
  using namespace map_hits_test;
  const auto policy = disc_test::make_policy<TestType>();
  constexpr float s = 0.02f;
  const std::uint16_t top = 65535;
  auto a = row_of(0, 0, 0, 4);
  const std::vector<hand_instance> inst{
      {a, {top, 65000, 30000, 1}, 100000, 0},  // 0: merges with 1 in finalize
      {a, {top, 600, 20000, 1}, 100000, 0},    // 1: the same voxels and descriptor
      {row_of(50, 0, 0, 6), std::vector<std::uint16_t>(6, 1), 5, 1},   // 2: nothing passes
      {row_of(100, 0, 0, 3), std::vector<std::uint16_t>(3, 1), 1, 2},  // 3: seen once: kept
      {row_of(150, 0, 0, 5), {1, 2, 3, 1, 5}, 5, 3}};                  // 4: keeps 3
  auto cfg = small_config();
  cfg.frontend.voxel_size = s;
  cfg.min_voxel_hits = 2;
  cfg.min_voxels = 1;
  auto off = cfg;
  off.min_voxel_hits = 0;
  disc_test::require_disc_error([&] { disc::mapper<TestType>(policy, off, channels, channels); },
                                "min_voxel_hits must be >= 1");
  disc::mapper<TestType> m(policy, cfg, channels, channels);
  m.reset(hand_map(policy, s, inst), 0);
  const auto st = m.finalize();
  REQUIRE(st.merged == 1);
  REQUIRE(st.dropped == 1);
  REQUIRE(st.pruned_voxels == 6 + 2);
  REQUIRE(st.instances == 3);
  REQUIRE(m.map().resolve(policy, 1) == 0);
  REQUIRE(m.map().resolve(policy, 2) == disc::instance_record::none);
  REQUIRE(m.map().voxels_of(policy, 0) == a);
  REQUIRE(m.map().hits_of(policy, 0) == std::vector<std::uint16_t>{top, top, 50000, 2});
  REQUIRE(m.map().record(policy, 0).observations == 200000);
  REQUIRE(m.map().hits_of(policy, 3) == std::vector<std::uint16_t>(3, 1));
  REQUIRE(m.map().hits_of(policy, 4) == std::vector<std::uint16_t>{2, 3, 5});
  const auto four = m.map().voxels_of(policy, 4);
  REQUIRE(four
          == std::vector<disc::voxel_key>{inst[4].voxels[1], inst[4].voxels[2], inst[4].voxels[4]});
  REQUIRE(same_box(m.map().record(policy, 4).box,
                   cubes_of({four[0].bits, four[1].bits, four[2].bits}, s)));
  REQUIRE(m.map().voxel_count() == 4 + 3 + 3);

  // A frame seen again on a map whose hits are at the top leaves them there.
  const disc_test::temp_dir dir("disc_hits_");
  disc::mapper<TestType> seen(policy, small_config(), channels, channels);
  std::mt19937 rng(5);
  const auto f = random_frame(policy, rng);
  seen.integrate(f.input());
  disc::save_map(policy, seen.map(), seen.frames(), dir.path / "a.discmap");
  auto full = disc::load_map(policy, dir.path / "a.discmap");
  disc::fill(policy, full.map.hits_storage().first(full.map.heap_used()), top);
  seen.reset(std::move(full.map), full.frames);
  const auto before = hits_by_id(policy, seen.map());
  seen.integrate(f.input());
  const auto after = hits_by_id(policy, seen.map());
  std::size_t checked = 0;
  for (const auto& [id, c] : before) {
    const auto& now = after.at(seen.map().resolve(policy, id));
    for (const auto& [k, h] : c) {
      REQUIRE(now.at(k) == top);
      ++checked;
    }
  }
  REQUIRE(checked > 100);
}

TEMPLATE_TEST_CASE("hits survive save and load; older files load with one hit per voxel",
                   "[map][hits]", DISC_TEST_POLICIES) {
  using namespace map_hits_test;
  const auto policy = disc_test::make_policy<TestType>();
  disc::mapper<TestType> m(policy, small_config(), channels, channels);
  std::mt19937 rng(11);
  for (int frame = 0; frame < 5; ++frame)
    m.integrate(random_frame(policy, rng).input());
  const auto want = hits_by_id(policy, m.map());
  std::uint32_t most = 0;
  for (const auto& [id, c] : want)
    for (const auto& [k, h] : c)
      most = std::max(most, h);
  REQUIRE(most > 1);
  const disc_test::temp_dir dir("disc_hits_");
  const auto file = dir.path / "m.discmap";
  disc::save_map(policy, m.map(), m.frames(), file);
  REQUIRE(hits_by_id(policy, disc::load_map(policy, file).map) == want);

  const auto bytes = read_bytes(file);
  for (const std::uint32_t version : {1u, 2u}) {
    CAPTURE(version);
    write_bytes(dir.path / "old.discmap", map_old_formats::as_version(bytes, version));
    const auto old = disc::load_map(policy, dir.path / "old.discmap");
    auto ones = want;
    for (auto& [id, c] : ones)
      for (auto& [k, h] : c)
        h = 1;
    REQUIRE(hits_by_id(policy, old.map) == ones);
  }
  // The hits are covered by the checksum, and a count of 0 (no observation) is rejected.
  std::uint64_t ids = 0, voxels = 0;
  std::memcpy(&ids, bytes.data() + 28, 8);
  std::memcpy(&voxels, bytes.data() + 36, 8);
  REQUIRE(voxels > 0);
  const std::size_t hits_at = 52 + ids * 52 + voxels * 8;
  auto flipped = bytes;
  flipped[hits_at + 1] ^= 0x01;
  write_bytes(dir.path / "bad.discmap", flipped);
  disc_test::require_disc_error([&] { (void)disc::load_map(policy, dir.path / "bad.discmap"); },
                                "checksum mismatch");
  auto zero = bytes;
  zero.resize(zero.size() - 8);
  zero[hits_at] = zero[hits_at + 1] = 0;
  const std::uint64_t hash = disc::detail::fnv1a(zero, zero.size());
  zero.insert(zero.end(), reinterpret_cast<const char*>(&hash),
              reinterpret_cast<const char*>(&hash) + 8);
  write_bytes(dir.path / "zero.discmap", zero);
  disc_test::require_disc_error([&] { (void)disc::load_map(policy, dir.path / "zero.discmap"); },
                                "voxel 0 has no hits");
}

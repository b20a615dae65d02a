// The two voxelize paths: by sorting voxel keys, and by the hash map's index mode.
#pragma once

#include <disc/core.hpp>
#include <disc/hash/hash_map.hpp>
#include <disc/voxel/voxel_key.hpp>

#include <cstdint>
#include <string>

namespace disc::detail {

inline constexpr std::uint32_t no_voxel = ~std::uint32_t(0);

/// A voxel's running sum: point offsets from the voxel's corner (small numbers, so float sums
/// keep their precision anywhere in the world) and the point count.
struct voxel_accumulator {
  float x = 0, y = 0, z = 0;
  std::uint32_t n = 0;
  DISC_HD friend voxel_accumulator operator+(voxel_accumulator a, voxel_accumulator b) {
    return {a.x + b.x, a.y + b.y, a.z + b.z, a.n + b.n};
  }
};

/// Counts non-finite points, finds the first finite point whose voxel is out of range, and bounds
/// the voxel coordinates of the others.
struct point_census {
  std::uint64_t ok = 0;  ///< points with a voxel
  std::uint64_t non_finite = 0;
  std::uint64_t first_out_of_range = ~std::uint64_t(0);
  vec3<std::int32_t> lo{voxel_key::max_coordinate, voxel_key::max_coordinate,
                        voxel_key::max_coordinate};
  vec3<std::int32_t> hi{voxel_key::min_coordinate, voxel_key::min_coordinate,
                        voxel_key::min_coordinate};
  DISC_HD friend point_census operator+(point_census a, point_census b) {
    return {
        a.ok + b.ok, a.non_finite + b.non_finite,
        a.first_out_of_range < b.first_out_of_range ? a.first_out_of_range : b.first_out_of_range,
        min(a.lo, b.lo), max(a.hi, b.hi)};
  }
};

/// The census of one point p, named `index` should it be out of range.
DISC_HD inline point_census census_of(vec3f p, float voxel_size, std::uint64_t index) {
  voxel_key k;
  const voxel_status st = voxel_of(p, voxel_size, k);
  point_census c;
  c.ok = st == voxel_status::ok ? 1u : 0u;
  c.non_finite = st == voxel_status::non_finite ? 1u : 0u;
  c.first_out_of_range = st == voxel_status::out_of_range ? index : ~std::uint64_t(0);
  if (st == voxel_status::ok) c.lo = c.hi = k.coordinates();
  return c;
}

/// The census of point i alone.
struct census_of_point {
  view<const vec3f> points;
  float voxel_size;
  DISC_HD point_census operator()(std::size_t i) const {
    return census_of(points[i], voxel_size, i);
  }
};

template <class P>
point_census census(const P& policy, view<const vec3f> points, float voxel_size) {
  return transform_reduce(policy, points.size(), census_of_point{points, voxel_size},
                          point_census{}, plus{});
}

/// Voxel keys as integers ordered like the keys: the key's own 64 bits.
struct full_key_code {
  using type = std::uint64_t;
  static constexpr type skipped = ~type(0);
  DISC_HD type encode(voxel_key k) const { return k.bits; }
  DISC_HD voxel_key decode(type c) const { return {c}; }
};

/// Voxel keys relative to the points' voxel bounds, packed x-major into 32 bits: a frame spans far
/// fewer than 2^32 cells, and 32-bit keys halve the radix sort's passes.
struct frame_key_code {
  using type = std::uint32_t;
  static constexpr type skipped = ~type(0);
  vec3<std::int32_t> lo;
  std::uint32_t ny, nz;  // extents in y and z

  /// The code for the bounds [lo, hi], if their cell count leaves room for `skipped`.
  static bool fits(vec3<std::int32_t> lo, vec3<std::int32_t> hi) {
    if (hi.x < lo.x) return false;
    const std::uint64_t cells = std::uint64_t(hi.x - lo.x + 1) * std::uint64_t(hi.y - lo.y + 1)
                                * std::uint64_t(hi.z - lo.z + 1);
    return cells < skipped;
  }
  DISC_HD type encode(voxel_key k) const {
    return (static_cast<type>(k.x() - lo.x) * ny + static_cast<type>(k.y() - lo.y)) * nz
           + static_cast<type>(k.z() - lo.z);
  }
  DISC_HD voxel_key decode(type c) const {
    const auto z = static_cast<std::int32_t>(c % nz);
    c /= nz;
    const auto y = static_cast<std::int32_t>(c % ny);
    const auto x = static_cast<std::int32_t>(c / ny);
    return voxel_key::pack(x + lo.x, y + lo.y, z + lo.z);
  }
};

/// The outputs both paths fill (see voxel_grid).
template <class M>
struct voxel_outputs {
  buffer<voxel_key, M> keys;
  buffer<std::uint32_t, M> counts;
  buffer<vec3f, M> centroids;
  buffer<std::uint32_t, M> point_voxel;
};

/// Writes unique voxel j's key, count and centroid from its sum (see finish_voxels).
struct write_voxel {
  view<const std::uint64_t> keys;
  view<const voxel_accumulator> sums;
  view<const std::uint32_t> order;
  float voxel_size;
  view<voxel_key> k;
  view<std::uint32_t> c;
  view<vec3f> g;
  DISC_HD void operator()(std::size_t j) const {
    voxel_accumulator a = sums[order.empty() ? j : order[j]];
    const voxel_key key{keys[j]};
    vec3f corner = key.corner(voxel_size);
    float inv = 1.0f / static_cast<float>(a.n);
    k[j] = key;
    c[j] = a.n;
    g[j] = {corner.x + a.x * inv, corner.y + a.y * inv, corner.z + a.z * inv};
  }
};

/// Per unique voxel j (keys as raw bits, ascending): key, count and centroid from the sum at
/// `order[j]` (or j when `order` is empty).
template <class P, class M>
void finish_voxels(const P& policy, view<const std::uint64_t> keys,
                   view<const voxel_accumulator> sums, view<const std::uint32_t> order,
                   float voxel_size, voxel_outputs<M>& out) {
  out.keys = buffer<voxel_key, M>(policy, keys.size());
  out.counts = buffer<std::uint32_t, M>(policy, keys.size());
  out.centroids = buffer<vec3f, M>(policy, keys.size());
  for_each_index(policy, keys.size(),
                 write_voxel{keys, sums, order, voxel_size, out.keys.view(), out.counts.view(),
                             out.centroids.view()});
}

/// kv[i] = the code of point i's voxel (Code::skipped, which sorts last, for a point without
/// one), iv[i] = i: the pairs that voxelize_by_sort sorts.
template <class Code>
struct encode_point {
  view<const vec3f> points;
  float voxel_size;
  Code code;
  view<typename Code::type> kv;
  view<std::uint32_t> iv;
  DISC_HD void operator()(std::size_t i) const {
    voxel_key k;
    kv[i] = voxel_of(points[i], voxel_size, k) == voxel_status::ok ? code.encode(k)
                                                                   : Code::skipped;  // sort last
    iv[i] = static_cast<std::uint32_t>(i);
  }
};

/// ov[j] = sorted point j's offset from its voxel's corner, counted once.
template <class Code>
struct offset_in_voxel {
  view<const vec3f> points;
  float voxel_size;
  Code code;
  view<const typename Code::type> kv;
  view<const std::uint32_t> iv;
  view<voxel_accumulator> ov;
  DISC_HD void operator()(std::size_t j) const {
    vec3f d = points[iv[j]] - code.decode(kv[j]).corner(voxel_size);
    ov[j] = {d.x, d.y, d.z, 1};
  }
};

/// bv[j] = the raw key bits of code uk[j].
template <class Code>
struct decode_key_bits {
  Code code;
  view<const typename Code::type> uk;
  view<std::uint64_t> bv;
  DISC_HD void operator()(std::size_t j) const { bv[j] = code.decode(uk[j]).bits; }
};

/// rv[j] = 1 where sorted code j starts a new voxel (not the first), else 0; scanned, the voxel
/// index of position j.
template <class C>
struct new_voxel_flag {
  view<const C> kv;
  view<std::uint32_t> rv;
  DISC_HD void operator()(std::size_t j) const { rv[j] = (j > 0 && kv[j] != kv[j - 1]) ? 1u : 0u; }
};

/// pv[iv[j]] = rv[j]: the voxel of sorted point j, written back at its original index.
struct write_sorted_point_voxel {
  view<const std::uint32_t> iv, rv;
  view<std::uint32_t> pv;
  DISC_HD void operator()(std::size_t j) const { pv[iv[j]] = rv[j]; }
};

/// Sort path: sort (key code, point id) pairs, reduce runs of equal keys. Codes are integers so
/// that both backends use a radix sort.
template <class P, class Code, class M = memory_space_t<P>>
voxel_outputs<M> voxelize_by_sort(const P& policy, view<const vec3f> points, float voxel_size,
                                  std::size_t valid, bool want_point_voxel, Code code) {
  using C = typename Code::type;
  const std::size_t n = points.size();
  buffer<C, M> keys(policy, n);
  buffer<std::uint32_t, M> ids(policy, n);
  auto kv = keys.view();
  auto iv = ids.view();
  for_each_index(policy, n, encode_point<Code>{points, voxel_size, code, kv, iv});
  sort_by_key(policy, keys, ids);
  buffer<voxel_accumulator, M> offsets(policy, valid);
  for_each_index(policy, valid,
                 offset_in_voxel<Code>{points, voxel_size, code, kv, iv, offsets.view()});
  buffer<C, M> unique_keys(policy, valid);
  buffer<voxel_accumulator, M> sums(policy, valid);
  std::size_t u = reduce_by_key(policy, keys.view().first(valid), offsets, unique_keys, sums);
  buffer<std::uint64_t, M> bits(policy, u);
  for_each_index(policy, u, decode_key_bits<Code>{code, unique_keys.view(), bits.view()});
  voxel_outputs<M> out;
  finish_voxels(policy, view<const std::uint64_t>(bits.view()),
                view<const voxel_accumulator>(sums.view().first(u)), {}, voxel_size, out);
  if (want_point_voxel) {
    out.point_voxel = buffer<std::uint32_t, M>(policy, n);
    auto pv = out.point_voxel.view();
    fill(policy, pv, no_voxel);
    buffer<std::uint32_t, M> run(policy, valid);
    for_each_index(policy, valid, new_voxel_flag<C>{kv, run.view()});
    inclusive_scan(policy, run, run);
    for_each_index(policy, valid, write_sorted_point_voxel{iv, run.view(), pv});
  }
  return out;
}

/// Whether point i has a voxel (finite, in range).
struct has_voxel {
  view<const vec3f> points;
  float voxel_size;
  DISC_HD bool operator()(std::uint32_t i) const {
    voxel_key k;
    return voxel_of(points[i], voxel_size, k) == voxel_status::ok;
  }
};

/// kv[j] = the voxel of point iv[j].
struct write_voxel_key {
  view<const vec3f> points;
  view<const std::uint32_t> iv;
  float voxel_size;
  view<voxel_key> kv;
  DISC_HD void operator()(std::size_t j) const { voxel_of(points[iv[j]], voxel_size, kv[j]); }
};

/// Adds point iv[j]'s offset from its voxel's corner, and one point, to its voxel's sum
/// sv[xv[j]] (atomically: many points share a voxel).
struct accumulate_point {
  view<const vec3f> points;
  view<const std::uint32_t> iv;
  view<const voxel_key> kv;
  float voxel_size;
  view<voxel_accumulator> sv;
  view<const std::uint32_t> xv;
  DISC_HD void operator()(std::size_t j) const {
    vec3f d = points[iv[j]] - kv[j].corner(voxel_size);
    voxel_accumulator& a = sv[xv[j]];
    atomic_fetch_add(a.x, d.x);
    atomic_fetch_add(a.y, d.y);
    atomic_fetch_add(a.z, d.z);
    atomic_fetch_add(a.n, 1u);
  }
};

/// bv[mi[j]] = the raw bits of key mk[j]: the map's keys ordered by their dense index.
struct write_bits_by_index {
  view<const voxel_key> mk;
  view<const std::uint32_t> mi;
  view<std::uint64_t> bv;
  DISC_HD void operator()(std::size_t j) const { bv[mi[j]] = mk[j].bits; }
};

/// pv[iv[j]] = rk[xv[j]]: the rank of point iv[j]'s voxel in key order.
struct write_hashed_point_voxel {
  view<const std::uint32_t> iv, xv, rk;
  view<std::uint32_t> pv;
  DISC_HD void operator()(std::size_t j) const { pv[iv[j]] = rk[xv[j]]; }
};

/// Hash path: dense voxel indices from the hash map's index mode, sums by atomics, then the
/// (few) unique keys sorted so the result is ordered like the sort path's.
template <class P, class M = memory_space_t<P>>
voxel_outputs<M> voxelize_by_hash(const P& policy, view<const vec3f> points, float voxel_size,
                                  std::size_t valid, bool want_point_voxel) {
  const std::size_t n = points.size();
  buffer<std::uint32_t, M> ids(policy, n);
  std::size_t m = select_indices(policy, n, ids, has_voxel{points, voxel_size});
  require(m == valid, "disc::voxelize", "internal: valid point count changed");
  auto iv = ids.view();
  buffer<voxel_key, M> keys(policy, m);
  auto kv = keys.view();
  for_each_index(policy, m, write_voxel_key{points, iv, voxel_size, kv});
  hash_map<voxel_key, std::uint32_t, M> map(policy, m);
  buffer<std::uint32_t, M> index(policy, m);
  const std::size_t u = map.insert_index(policy, keys, index);
  buffer<voxel_accumulator, M> sums(policy, u);
  fill(policy, sums, voxel_accumulator{});
  auto xv = index.view();
  for_each_index(policy, m, accumulate_point{points, iv, kv, voxel_size, sums.view(), xv});
  auto [map_keys, map_index] = map.retrieve_all(policy);
  buffer<std::uint64_t, M> by_index(policy, u);
  for_each_index(policy, u,
                 write_bits_by_index{map_keys.view(), map_index.view(), by_index.view()});
  buffer<std::uint32_t, M> order(policy, u);
  sequence(policy, order);
  sort_by_key(policy, by_index, order);
  voxel_outputs<M> out;
  finish_voxels(policy, view<const std::uint64_t>(by_index.view()),
                view<const voxel_accumulator>(sums.view()), view<const std::uint32_t>(order.view()),
                voxel_size, out);
  if (want_point_voxel) {
    buffer<std::uint32_t, M> rank(policy, u);
    buffer<std::uint32_t, M> positions(policy, u);
    sequence(policy, positions);
    scatter(policy, positions, order, rank);
    out.point_voxel = buffer<std::uint32_t, M>(policy, n);
    auto pv = out.point_voxel.view();
    fill(policy, pv, no_voxel);
    for_each_index(policy, m, write_hashed_point_voxel{iv, xv, rank.view(), pv});
  }
  return out;
}

}  // namespace disc::detail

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
  std::uint64_t non_finite = 0;
  std::uint64_t first_out_of_range = ~std::uint64_t(0);
  vec3<std::int32_t> lo{voxel_key::max_coordinate, voxel_key::max_coordinate,
                        voxel_key::max_coordinate};
  vec3<std::int32_t> hi{voxel_key::min_coordinate, voxel_key::min_coordinate,
                        voxel_key::min_coordinate};
  DISC_HD friend point_census operator+(point_census a, point_census b) {
    return {
        a.non_finite + b.non_finite,
        a.first_out_of_range < b.first_out_of_range ? a.first_out_of_range : b.first_out_of_range,
        min(a.lo, b.lo), max(a.hi, b.hi)};
  }
};

template <class P>
point_census census(const P& policy, view<const vec3f> points, float voxel_size) {
  return transform_reduce(
      policy, points.size(),
      [=] DISC_HD(std::size_t i) {
        voxel_key k;
        voxel_status st = voxel_of(points[i], voxel_size, k);
        point_census c;
        c.non_finite = st == voxel_status::non_finite ? 1u : 0u;
        c.first_out_of_range = st == voxel_status::out_of_range ? i : ~std::uint64_t(0);
        if (st == voxel_status::ok) c.lo = c.hi = k.coordinates();
        return c;
      },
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

/// Per unique voxel j (keys as raw bits, ascending): key, count and centroid from the sum at
/// `order[j]` (or j when `order` is empty).
template <class P, class M>
void finish_voxels(const P& policy, view<const std::uint64_t> keys,
                   view<const voxel_accumulator> sums, view<const std::uint32_t> order,
                   float voxel_size, voxel_outputs<M>& out) {
  out.keys = buffer<voxel_key, M>(policy, keys.size());
  out.counts = buffer<std::uint32_t, M>(policy, keys.size());
  out.centroids = buffer<vec3f, M>(policy, keys.size());
  auto k = out.keys.view();
  auto c = out.counts.view();
  auto g = out.centroids.view();
  for_each_index(policy, keys.size(), [=] DISC_HD(std::size_t j) {
    voxel_accumulator a = sums[order.empty() ? j : order[j]];
    const voxel_key key{keys[j]};
    vec3f corner = key.corner(voxel_size);
    float inv = 1.0f / static_cast<float>(a.n);
    k[j] = key;
    c[j] = a.n;
    g[j] = {corner.x + a.x * inv, corner.y + a.y * inv, corner.z + a.z * inv};
  });
}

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
  for_each_index(policy, n, [=] DISC_HD(std::size_t i) {
    voxel_key k;
    kv[i] = voxel_of(points[i], voxel_size, k) == voxel_status::ok ? code.encode(k)
                                                                   : Code::skipped;  // sort last
    iv[i] = static_cast<std::uint32_t>(i);
  });
  sort_by_key(policy, keys, ids);
  buffer<voxel_accumulator, M> offsets(policy, valid);
  auto ov = offsets.view();
  for_each_index(policy, valid, [=] DISC_HD(std::size_t j) {
    vec3f d = points[iv[j]] - code.decode(kv[j]).corner(voxel_size);
    ov[j] = {d.x, d.y, d.z, 1};
  });
  buffer<C, M> unique_keys(policy, valid);
  buffer<voxel_accumulator, M> sums(policy, valid);
  std::size_t u = reduce_by_key(policy, keys.view().first(valid), offsets, unique_keys, sums);
  buffer<std::uint64_t, M> bits(policy, u);
  auto uk = unique_keys.view();
  auto bv = bits.view();
  for_each_index(policy, u, [=] DISC_HD(std::size_t j) { bv[j] = code.decode(uk[j]).bits; });
  voxel_outputs<M> out;
  finish_voxels(policy, view<const std::uint64_t>(bits.view()),
                view<const voxel_accumulator>(sums.view().first(u)), {}, voxel_size, out);
  if (want_point_voxel) {
    out.point_voxel = buffer<std::uint32_t, M>(policy, n);
    auto pv = out.point_voxel.view();
    fill(policy, pv, no_voxel);
    buffer<std::uint32_t, M> run(policy, valid);
    auto rv = run.view();
    for_each_index(policy, valid,
                   [=] DISC_HD(std::size_t j) { rv[j] = (j > 0 && kv[j] != kv[j - 1]) ? 1u : 0u; });
    inclusive_scan(policy, run, run);
    for_each_index(policy, valid, [=] DISC_HD(std::size_t j) { pv[iv[j]] = rv[j]; });
  }
  return out;
}

/// Hash path: dense voxel indices from the hash map's index mode, sums by atomics, then the
/// (few) unique keys sorted so the result is ordered like the sort path's.
template <class P, class M = memory_space_t<P>>
voxel_outputs<M> voxelize_by_hash(const P& policy, view<const vec3f> points, float voxel_size,
                                  std::size_t valid, bool want_point_voxel) {
  const std::size_t n = points.size();
  buffer<std::uint32_t, M> ids(policy, n);
  std::size_t m = select_indices(policy, n, ids, [=] DISC_HD(std::uint32_t i) {
    voxel_key k;
    return voxel_of(points[i], voxel_size, k) == voxel_status::ok;
  });
  require(m == valid, "disc::voxelize", "internal: valid point count changed");
  auto iv = ids.view();
  buffer<voxel_key, M> keys(policy, m);
  auto kv = keys.view();
  for_each_index(policy, m,
                 [=] DISC_HD(std::size_t j) { voxel_of(points[iv[j]], voxel_size, kv[j]); });
  hash_map<voxel_key, std::uint32_t, M> map(policy, m);
  buffer<std::uint32_t, M> index(policy, m);
  const std::size_t u = map.insert_index(policy, keys, index);
  buffer<voxel_accumulator, M> sums(policy, u);
  fill(policy, sums, voxel_accumulator{});
  auto sv = sums.view();
  auto xv = index.view();
  for_each_index(policy, m, [=] DISC_HD(std::size_t j) {
    vec3f d = points[iv[j]] - kv[j].corner(voxel_size);
    voxel_accumulator& a = sv[xv[j]];
    atomic_fetch_add(a.x, d.x);
    atomic_fetch_add(a.y, d.y);
    atomic_fetch_add(a.z, d.z);
    atomic_fetch_add(a.n, 1u);
  });
  auto [map_keys, map_index] = map.retrieve_all(policy);
  buffer<std::uint64_t, M> by_index(policy, u);
  auto bv = by_index.view();
  auto mk = map_keys.view();
  auto mi = map_index.view();
  for_each_index(policy, u, [=] DISC_HD(std::size_t j) { bv[mi[j]] = mk[j].bits; });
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
    auto rk = rank.view();
    fill(policy, pv, no_voxel);
    for_each_index(policy, m, [=] DISC_HD(std::size_t j) { pv[iv[j]] = rk[xv[j]]; });
  }
  return out;
}

}  // namespace disc::detail

// The passes of voxelize_segments: the kept points' census, the (segment, voxel) sort, runs and
// their sums, and the per-voxel outputs.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/copy.hpp>
#include <disc/core/detail/segmented_reduce.hpp>
#include <disc/core/detail/sort_bits.hpp>
#include <disc/core/numeric.hpp>
#include <disc/core/sort.hpp>
#include <disc/geometry/normals.hpp>
#include <disc/voxel/detail/voxelize_impl.hpp>
#include <disc/voxel/voxel_key.hpp>

#include <cstdint>
#include <tuple>

namespace disc::detail {

/// A (segment, voxel) run's sums: point offsets from the voxel corner, normals, unit viewing
/// directions and the count.
struct segment_voxel_sum {
  vec3f offset{}, normal{}, view_dir{};
  std::uint32_t count = 0;
  DISC_HD friend segment_voxel_sum operator+(const segment_voxel_sum& a,
                                             const segment_voxel_sum& b) {
    return {a.offset + b.offset, a.normal + b.normal, a.view_dir + b.view_dir, a.count + b.count};
  }
};

/// What the voxelization reads per point: position, segment, keep flag and normal.
struct segment_point_source {
  view<const vec3f> points;
  view<const std::uint32_t> segment;  ///< per point
  view<const std::uint8_t> keep;      ///< per point, or empty: all kept
  view<const vec3f> normals;          ///< per point, or empty: zero normals
  float voxel_size = 0;

  DISC_HD bool kept(std::size_t i, voxel_key& k) const {
    if (!keep.empty() && keep[i] == 0) return false;
    return voxel_of(points[i], voxel_size, k) == voxel_status::ok;
  }
};

/// Point i's census term: nothing for a dropped point, else its voxel status and key.
struct kept_point_census {
  segment_point_source src;
  DISC_HD point_census operator()(std::size_t i) const {
    if (!src.keep.empty() && src.keep[i] == 0) return {};
    return census_of(src.points[i], src.voxel_size, i);
  }
};

/// Census of the kept points only (non-finite, out of range, voxel bounds).
template <class P>
point_census kept_census(const P& policy, const segment_point_source& src) {
  return transform_reduce(policy, src.points.size(), kept_point_census{src}, point_census{},
                          plus{});
}

/// Whether point i is kept and has a voxel.
struct is_kept_point {
  segment_point_source src;
  DISC_HD bool operator()(std::uint32_t i) const {
    voxel_key k;
    return src.kept(i, k);
  }
};

/// Writes kv[j] = point iv[j]'s segment (above the low code_bits bits) and frame-relative voxel
/// code.
struct write_segment_voxel_code {
  segment_point_source src;
  view<const std::uint32_t> iv;
  view<std::uint64_t> kv;
  frame_key_code code;
  int code_bits;
  DISC_HD void operator()(std::size_t j) const {
    voxel_key k;
    voxel_of(src.points[iv[j]], src.voxel_size, k);
    kv[j] = (std::uint64_t{src.segment[iv[j]]} << code_bits) | code.encode(k);
  }
};

/// Writes kv[j] = the voxel key bits of point iv[j].
struct write_voxel_bits {
  segment_point_source src;
  view<const std::uint32_t> iv;
  view<std::uint64_t> kv;
  DISC_HD void operator()(std::size_t j) const {
    voxel_key k;
    voxel_of(src.points[iv[j]], src.voxel_size, k);
    kv[j] = k.bits;
  }
};

/// The ids of the kept points in (segment, voxel key) order, stable in point order. Segments are
/// below `segments`; a frame's voxel bounds give its points a code of a few tens of bits, so the
/// (segment, code) key sorts in about 5 radix passes instead of 8.
template <class P, class M = memory_space_t<P>>
buffer<std::uint32_t, M> sort_segment_points(const P& policy, const segment_point_source& src,
                                             const point_census& c, std::uint32_t segments) {
  const std::size_t m = c.ok;  // the census counted the kept points with a voxel
  buffer<std::uint32_t, M> ids(policy, m);
  detail::select_indices_known(policy, src.points.size(), ids, is_kept_point{src});
  buffer<std::uint64_t, M> keys(policy, m);
  if (frame_key_code::fits(c.lo, c.hi)) {
    const frame_key_code code{c.lo, std::uint32_t(c.hi.y - c.lo.y + 1),
                              std::uint32_t(c.hi.z - c.lo.z + 1)};
    const std::uint64_t cells = std::uint64_t(c.hi.x - c.lo.x + 1) * code.ny * code.nz;
    const int code_bits = key_bits_for(cells - 1);
    for_each_index(policy, m,
                   write_segment_voxel_code{src, ids.view(), keys.view(), code, code_bits});
    sort_by_key_bits(policy, keys, ids, code_bits + key_bits_for(segments > 0 ? segments - 1 : 0));
    return ids;
  }
  for_each_index(policy, m, write_voxel_bits{src, ids.view(), keys.view()});
  sort_by_key(policy, keys, ids);
  buffer<std::uint32_t, M> seg(policy, m);
  gather(policy, ids, src.segment, seg);
  sort_by_key(policy, seg, ids);  // stable: the voxel order within a segment survives
  return ids;
}

/// Writes keys[j] = the voxel of sorted point ids[j], head[j] = 1 where it starts a (segment,
/// voxel) run, and its contribution. The previous point's voxel is recomputed, not read, so one
/// launch does it all.
struct write_run_head_and_sum {
  segment_point_source src;
  view<const std::uint32_t> ids;
  view<voxel_key> keys;
  view<std::uint32_t> head;
  view<segment_voxel_sum> sums;
  vec3f camera_centre;
  DISC_HD void operator()(std::size_t j) const {
    const std::uint32_t i = ids[j];
    voxel_key k, before;
    voxel_of(src.points[i], src.voxel_size, k);
    keys[j] = k;
    if (j > 0) voxel_of(src.points[ids[j - 1]], src.voxel_size, before);
    head[j] = (j == 0 || before != k || src.segment[ids[j - 1]] != src.segment[i]) ? 1u : 0u;
    const vec3f p = src.points[i];
    sums[j] = {p - k.corner(src.voxel_size), src.normals.empty() ? vec3f{0, 0, 0} : src.normals[i],
               normalized_or_zero(p - camera_centre), 1u};
  }
};

/// Writes fv[run] = j where sorted point j starts a run (rv holds run id + 1 per point), and
/// fv[runs] = the point count after the last: the runs as CSR offsets.
struct write_run_first {
  view<const std::uint32_t> rv;
  view<std::uint32_t> fv;
  DISC_HD void operator()(std::size_t j) const {
    if (j == 0 || rv[j] != rv[j - 1]) fv[rv[j] - 1] = static_cast<std::uint32_t>(j);
    if (j + 1 == rv.size()) fv[rv[j]] = static_cast<std::uint32_t>(rv.size());
  }
};

/// Voxel r's outputs (key, count, centroid, normal, view direction) from its run's sums, added by
/// one thread in point order (the same sums on both backends: runs are the few points of one
/// voxel, too short for a block each), and the segment offsets that start at it.
struct write_segment_voxel {
  segment_point_source src;
  view<const std::uint32_t> iv, fv;
  view<const voxel_key> pk;
  view<const segment_voxel_sum> contrib;
  view<voxel_key> kv;
  view<std::uint32_t> cv;
  view<vec3f> gv, nv, dv;
  view<std::uint32_t> offsets;  ///< segments + 1

  DISC_HD std::uint32_t segment(std::size_t r) const { return src.segment[iv[fv[r]]]; }
  DISC_HD void operator()(std::size_t r) const {
    const segment_voxel_sum s = fold_range<segment_voxel_sum>(
        fv[r], fv[r + 1], element_at<segment_voxel_sum>{contrib}, plus{});
    const voxel_key k = pk[fv[r]];
    kv[r] = k;
    cv[r] = s.count;
    gv[r] = k.corner(src.voxel_size) + s.offset * (1.0f / static_cast<float>(s.count));
    nv[r] = normalized_or_zero(s.normal);
    dv[r] = normalized_or_zero(s.view_dir);
    // Runs are sorted by segment: run r starts every segment after the previous run's.
    const std::uint32_t seg = segment(r), runs = static_cast<std::uint32_t>(kv.size());
    for (std::uint32_t t = r == 0 ? 0 : segment(r - 1) + 1; t <= seg; ++t)
      offsets[t] = static_cast<std::uint32_t>(r);
    if (r + 1 == runs)
      for (std::uint32_t t = seg + 1; t < offsets.size(); ++t)
        offsets[t] = runs;
  }
};

/// Reduces the sorted points' runs into the voxels of `out` (keys, counts, centroids, normals,
/// view directions) and the per-segment offsets.
template <class P, class Out>
void finish_segment_voxels(const P& policy, const segment_point_source& src,
                           const buffer<std::uint32_t, memory_space_t<P>>& ids, vec3f camera_centre,
                           Out& out) {
  using M = memory_space_t<P>;
  const std::size_t m = ids.size();
  buffer<std::uint32_t, M> run(policy, m);
  buffer<segment_voxel_sum, M> contrib(policy, m);
  buffer<voxel_key, M> point_keys(policy, m);
  for_each_index(policy, m,
                 write_run_head_and_sum{src, ids.view(), point_keys.view(), run.view(),
                                        contrib.view(), camera_centre});
  inclusive_scan(policy, run, run);  // run id + 1
  const std::size_t u = m == 0 ? 0 : std::get<0>(read_each(policy, run.view().subview(m - 1, 1)));
  buffer<std::uint32_t, M> first(policy, u + 1);
  out.offsets = buffer<std::uint32_t, M>(policy, std::size_t{out.segment_count} + 1);
  if (m == 0) fill(policy, out.offsets, 0u);
  for_each_index(policy, m, write_run_first{run.view(), first.view()});
  out.keys = buffer<voxel_key, M>(policy, u);
  out.counts = buffer<std::uint32_t, M>(policy, u);
  out.centroids = buffer<vec3f, M>(policy, u);
  out.normals = buffer<vec3f, M>(policy, u);
  out.view_dirs = buffer<vec3f, M>(policy, u);
  for_each_index(
      policy, u,
      write_segment_voxel{src, ids.view(), first.view(), point_keys.view(), contrib.view(),
                          out.keys.view(), out.counts.view(), out.centroids.view(),
                          out.normals.view(), out.view_dirs.view(), out.offsets.view()});
}

}  // namespace disc::detail

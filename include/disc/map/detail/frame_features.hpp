// A frame's segments as mapper nodes (enough voxels, boxes), their DINO descriptors and
// distinctiveness-pooled CLIP features with view quality, the frame checks, and the small
// map-wide passes of finalize.
#pragma once

#include <disc/core/detail/accessible.hpp>
#include <disc/core/detail/segmented_reduce.hpp>
#include <disc/features/distinctiveness.hpp>
#include <disc/features/mask_pooling.hpp>
#include <disc/features/view_quality.hpp>
#include <disc/map/detail/apply.hpp>
#include <disc/map/detail/segment_colour.hpp>
#include <disc/map/frontend.hpp>
#include <disc/map/mapper_config.hpp>

#include <cstdint>
#include <string>

namespace disc::detail {

/// The front end's segments that are integrated.
template <memory_space M>
struct segment_nodes {
  buffer<std::uint32_t, M> begin;        ///< first voxel in the front end's voxels
  buffer<std::uint32_t, M> voxel_count;  ///< voxels
  buffer<std::uint32_t, M> mask;         ///< the frame's mask index
  buffer<aabb<float>, M> boxes;          ///< union of the voxels' cubes
  std::size_t count = 0;
  std::size_t voxels = 0;  ///< their voxels in all
};

/// Whether front-end segment i has at least min_voxels voxels (at least one).
struct has_min_voxels {
  view<const std::uint32_t> offsets;
  std::uint32_t min_voxels;
  DISC_HD bool operator()(std::uint32_t i) const {
    return offsets[i + 1] - offsets[i] >= (min_voxels > 0 ? min_voxels : 1u);
  }
};

/// The integrated segments and their voxels, counted in one pass.
struct segment_census {
  std::size_t segments = 0, voxels = 0;
  DISC_HD friend segment_census operator+(segment_census a, segment_census b) {
    return {a.segments + b.segments, a.voxels + b.voxels};
  }
};

/// Front-end segment i's census term.
struct segment_census_of {
  has_min_voxels kept;
  DISC_HD segment_census operator()(std::size_t i) const {
    const auto s = static_cast<std::uint32_t>(i);
    return kept(s) ? segment_census{1, kept.offsets[s + 1] - kept.offsets[s]} : segment_census{};
  }
};

/// Segment node j from front-end segment ids[j]: its first voxel, voxel count and mask.
struct segment_node_of {
  view<const std::uint32_t> offsets;
  view<std::uint32_t> ids;
  view<const std::uint32_t> kept;
  view<std::uint32_t> begin;
  view<std::uint32_t> count;
  view<std::uint32_t> mask;
  DISC_HD void operator()(std::size_t j) const {
    begin[j] = offsets[ids[j]];
    count[j] = offsets[ids[j] + 1] - offsets[ids[j]];
    mask[j] = kept[ids[j]];
  }
};

/// The cube of front-end voxel i.
struct voxel_cube_of {
  view<const voxel_key> keys;
  float size;
  DISC_HD aabb<float> operator()(std::size_t i) const {
    const vec3f lo = keys[i].corner(size);
    return {lo, lo + vec3f{size, size, size}};
  }
};

template <class P, class M>
segment_nodes<M> select_segments(const P& policy, const frontend_result<M>& fe,
                                 std::uint32_t min_voxels, const segment_census& c) {
  const std::size_t s = fe.voxels.segment_count;
  auto off = fe.voxels.offsets.view();
  segment_nodes<M> out;
  const has_min_voxels kept{off, min_voxels};
  out.count = c.segments;
  out.voxels = c.voxels;
  const std::size_t n = out.count;
  buffer<std::uint32_t, M> ids(policy, n);
  detail::select_indices_known(policy, s, ids, kept);
  out.begin = buffer<std::uint32_t, M>(policy, n);
  out.voxel_count = buffer<std::uint32_t, M>(policy, n);
  out.mask = buffer<std::uint32_t, M>(policy, n);
  out.boxes = buffer<aabb<float>, M>(policy, n);
  auto bv = out.begin.view();
  auto cv = out.voxel_count.view();
  for_each_index(
      policy, n,
      segment_node_of{off, ids.view(), fe.filtered.kept.view(), bv, cv, out.mask.view()});
  reduce_spans(policy, view<const std::uint32_t>(bv), view<const std::uint32_t>(cv),
               voxel_cube_of{fe.voxels.keys.view(), fe.voxels.voxel_size}, out.boxes.view(),
               aabb<float>::empty(), box_union{});
  return out;
}

/// Per segment node: DINO and CLIP rows, the CLIP view quality, and the mean colour with its
/// pixel weight.
template <memory_space M>
struct frame_feature_rows {
  buffer<float, M> dino, clip, quality, colour, colour_weight;
  [[nodiscard]] segment_features rows() const {
    return {dino.view(), clip.view(), quality.view(), colour.view(), colour_weight.view()};
  }
};

/// 1 where value i of the frame's rows (DINO, CLIP, quality, colour, colour weight, one after
/// the other) is not finite, or is a negative quality or weight; else 0.
struct is_bad_row_value {
  view<const float> parts[5];
  DISC_HD std::size_t operator()(std::size_t i) const {
    int k = 0;
    while (i >= parts[k].size())
      i -= parts[k++].size();
    const float x = parts[k].data()[i];
    const bool weight = k == 2 || k == 4;
    return (x - x == 0.0f && !(weight && x < 0.0f)) ? 0 : 1;  // NaN-safe under -ffast-math
  }
};

/// Counts, into bad_rows[0], the frame's row values that are not finite or are negative weights:
/// pooling and view quality keep finite inputs finite unless sums overflow, and this one pass
/// stands in for the banks' own scans, which the mapper skips (see disc::unchecked_t). Read
/// with the plan (frame_checks).
template <class P, class M>
void count_bad_rows(const P& policy, const frame_feature_rows<M>& r, view<std::size_t> bad_rows) {
  const is_bad_row_value f{
      {r.dino.view(), r.clip.view(), r.quality.view(), r.colour.view(), r.colour_weight.view()}};
  std::size_t n = 0;
  for (const auto& p : f.parts)
    n += p.size();
  transform_reduce_into(policy, n, f, std::size_t{0}, plus{}, bad_rows);
}

/// Element i of the rows (c per node) of the nodes' masks `mask`, from the pooled `features`.
struct mask_row_element {
  view<float> out;
  view<const float> features;
  view<const std::uint32_t> mask;
  std::size_t c;
  DISC_HD void operator()(std::size_t i) const {
    out[i] = features[std::size_t{mask[i / c]} * c + i % c];
  }
};

/// Rows of `pooled` for the segment nodes' masks, into `out` (a loop of for_each_indices).
template <class M>
auto node_rows_loop(const pooled_masks<M>& pooled, view<const std::uint32_t> mask,
                    buffer<float, M>& out) {
  const std::size_t c = pooled.channels;
  return index_loop{mask.size() * c, mask_row_element{out.view(), pooled.features.view(), mask, c}};
}

/// offsets[m] = the first voxel of mask m's segment: that of the first kept mask not below m.
struct mask_voxel_offset {
  view<std::uint32_t> offsets;
  view<const std::uint32_t> kept;
  view<const std::uint32_t> segment_offsets;
  DISC_HD void operator()(std::size_t m) const {
    offsets[m] = segment_offsets[lower_index(kept, static_cast<std::uint32_t>(m))];
  }
};

/// The per-mask voxel CSR of the front end's segments (segments are the kept masks, ascending),
/// so view_quality sees each mask's voxels.
template <class P, class M>
buffer<std::uint32_t, M> mask_voxel_offsets(const P& policy, const frontend_result<M>& fe,
                                            std::uint32_t masks) {
  buffer<std::uint32_t, M> out(policy, std::size_t{masks} + 1);
  for_each_index(policy, std::size_t{masks} + 1,
                 mask_voxel_offset{out.view(), fe.filtered.kept.view(), fe.voxels.offsets.view()});
  return out;
}

/// quality[j] = the CLIP view quality of segment node j's mask.
struct segment_quality {
  view<float> quality;
  view<const quality_factors> factors;
  view<const std::uint32_t> mask;
  DISC_HD void operator()(std::size_t j) const { quality[j] = factors[mask[j]].quality; }
};

/// Non-finite values in the frame's DINO features, CLIP features and CLIP global embedding.
struct frame_non_finite {
  std::size_t dino = 0, clip = 0, global = 0;
  DISC_HD friend frame_non_finite operator+(frame_non_finite a, frame_non_finite b) {
    return {a.dino + b.dino, a.clip + b.clip, a.global + b.global};
  }
};

/// What the frame's value checks find, counted on the device as the stages run and read with the
/// plan's census, before the map changes (each would otherwise be a wait for the device): the
/// non-finite grid values and the global embedding's length (validate_frame), and the bad row
/// values (frame_features).
template <memory_space M>
struct frame_checks {
  buffer<frame_non_finite, M> non_finite;  ///< one value
  buffer<std::size_t, M> bad_rows;         ///< one value
  buffer<float, M> global_sq;  ///< one value: the CLIP global embedding's squared length

  /// Throws disc::error for what the checks found (their values, read back).
  static void require_none(const frame_non_finite& nf, std::size_t bad_rows, float global_sq,
                           const char* where) {
    require_none_non_finite(nf.dino, where, "the DINO grid's features");
    require_none_non_finite(nf.clip, where, "the CLIP grid's features");
    require_none_non_finite(nf.global, where, "the CLIP grid's global_embedding");
    require(global_sq > 0.0f, where, "the CLIP grid's global_embedding has zero length");
    require(bad_rows == 0, where,
            std::to_string(bad_rows)
                + " values of the frame's segment features, view qualities or colours are not "
                  "finite or are negative weights (grid values so large that pooling overflows?)");
  }
};

/// The frame's segment nodes and their rows.
template <memory_space M>
struct frame_nodes {
  segment_nodes<M> segments;
  frame_feature_rows<M> rows;
};

/// The frame's segment nodes (those with min_voxels voxels) and their rows; the rows' check is
/// counted into checks.bad_rows. One wait for the device: the segments' census and both grids'
/// coverage counts come back together.
template <class P, class M, class T>
frame_nodes<M> frame_features(const P& policy, const frame_input<T>& f,
                              const frontend_result<M>& fe, std::uint32_t min_voxels,
                              const view_quality_config& qc, frame_checks<M>& checks) {
  static_assert(sizeof(vec3f) == 3 * sizeof(float), "vec3f is three packed floats");
  const mask_set ms{f.masks.labels, f.masks.binary, f.masks.count,
                    static_cast<std::uint32_t>(f.masks.height),
                    static_cast<std::uint32_t>(f.masks.width)};
  // validate_frame checked the grids' values and the front end the labels; the geometry comes
  // from the front end's voxels. The stages' own scans would repeat that (see unchecked_t).
  buffer<segment_census, M> census(policy, 1);
  transform_reduce_into(policy, fe.voxels.segment_count,
                        segment_census_of{has_min_voxels{fe.voxels.offsets.view(), min_voxels}},
                        segment_census{}, plus{}, census.view());
  auto dino_pending = coverage_unread(policy, f.dino.layout(), ms);
  auto clip_pending = coverage_unread(policy, f.clip.layout(), ms);
  const auto [c, dino_entries, clip_entries] =
      read_each(policy, census.view(), dino_pending.entries.view(), clip_pending.entries.view());
  frame_nodes<M> out{select_segments(policy, fe, min_voxels, c), {}};
  const segment_nodes<M>& seg = out.segments;
  const auto dino_cov =
      finish_coverage(policy, dino_pending, static_cast<std::size_t>(dino_entries));
  const auto cov = finish_coverage(policy, clip_pending, static_cast<std::size_t>(clip_entries));
  const auto dino = pool_masks(policy, unchecked, f.dino, dino_cov);
  buffer<float, M> d(policy, f.clip.patch_count());
  distinctiveness(policy, unchecked, f.clip, d);
  const auto clip = pool_masks(policy, unchecked, f.clip, cov, d.view());
  const auto offsets = mask_voxel_offsets(policy, fe, f.masks.count);
  const std::size_t v = fe.voxels.size();
  const segment_geometry geo{
      offsets.view(),
      view<const float>(reinterpret_cast<const float*>(fe.voxels.view_dirs.data()), 3 * v),
      view<const float>(reinterpret_cast<const float*>(fe.voxels.normals.data()), 3 * v)};
  const auto q = detail::view_quality_with(policy, f.clip, clip, geo, qc, checks.global_sq.view());
  frame_feature_rows<M>& rows = out.rows;
  rows.dino = buffer<float, M>(policy, seg.count * dino.channels);
  rows.clip = buffer<float, M>(policy, seg.count * clip.channels);
  rows.quality = buffer<float, M>(policy, seg.count);
  for_each_indices(
      policy, node_rows_loop(dino, seg.mask.view(), rows.dino),
      node_rows_loop(clip, seg.mask.view(), rows.clip),
      index_loop{seg.count, segment_quality{rows.quality.view(), q.view(), seg.mask.view()}});
  segment_colours(policy, f.masks, f.colour, seg.mask.view(), rows.colour, rows.colour_weight);
  count_bad_rows(policy, rows, checks.bad_rows.view());
  return out;
}

/// Value i of the three arrays one after the other, counted where it is not finite: one scan
/// (and one read back) for all three.
template <class T>
struct frame_non_finite_at {
  view<const T> dino, clip, global;
  [[nodiscard]] std::size_t size() const { return dino.size() + clip.size() + global.size(); }
  DISC_HD frame_non_finite operator()(std::size_t i) const {
    if (i < dino.size()) return {is_non_finite_at<T>{dino}(i), 0, 0};
    i -= dino.size();
    if (i < clip.size()) return {0, is_non_finite_at<T>{clip}(i), 0};
    return {0, 0, is_non_finite_at<T>{global}(i - clip.size())};
  }
};

/// The frame's checks against itself and the map (the front end checks depth, masks and pose):
/// sizes, channels and memory now; the grids' non-finite values counted into the returned checks
/// (frame_checks::require_none throws for them once they are read).
template <class P, class T, class M>
frame_checks<M> validate_frame(const P& policy, const frame_input<T>& f, const instance_map<M>& map,
                               const char* where) {
  validate(f.camera, where);
  auto grid_matches = [&](const patch_grid<T>& g, const char* name, std::uint32_t channels) {
    require(g.image_rows == static_cast<std::uint32_t>(f.camera.height)
                && g.image_cols == static_cast<std::uint32_t>(f.camera.width),
            where,
            std::string(name) + " grid covers " + std::to_string(g.image_cols) + " x "
                + std::to_string(g.image_rows) + " pixels but the camera is "
                + std::to_string(f.camera.width) + " x " + std::to_string(f.camera.height));
    require(g.channels == channels, where,
            std::string(name) + " grid has " + std::to_string(g.channels)
                + " channels but the map holds " + std::to_string(channels));
  };
  grid_matches(f.dino, "the DINO", map.dino().channels());
  grid_matches(f.clip, "the CLIP", map.clip().channels());
  require(f.colour.empty() || f.colour.size() == f.camera.pixel_count() * 3, where,
          "the colour image has " + std::to_string(f.colour.size())
              + " bytes, not width x height x 3 = " + std::to_string(f.camera.pixel_count() * 3));
  require_accessible(policy, f.colour, where, "colour image");
  validate(policy, unchecked, f.dino, where);
  validate(policy, unchecked, f.clip, where, true);
  const frame_non_finite_at<T> at{f.dino.features, f.clip.features, f.clip.global_embedding};
  frame_checks<M> checks{buffer<frame_non_finite, M>(policy, 1), buffer<std::size_t, M>(policy, 1),
                         buffer<float, M>(policy, 1)};
  transform_reduce_into(policy, at.size(), at, frame_non_finite{}, plus{},
                        checks.non_finite.view());
  global_square(policy, f.clip, checks.global_sq.view());
  return checks;
}

/// Whether instance i is alive with fewer voxels or observations than the minimums (drop_small).
struct is_small_record {
  view<instance_record> rec;
  std::uint32_t min_voxels;
  std::uint32_t min_observations;
  DISC_HD bool operator()(std::size_t i) const {
    return rec[i].alive
           && (rec[i].voxel_count < min_voxels || rec[i].observations < min_observations);
  }
};

/// 1 when instance i is small (is_small_record), else 0.
struct small_record_count {
  is_small_record small;
  DISC_HD std::size_t operator()(std::size_t i) const { return small(i) ? 1u : 0u; }
};

/// The voxels of instance i when it is small (is_small_record), else 0.
struct small_record_voxels {
  is_small_record small;
  view<instance_record> rec;
  DISC_HD std::size_t operator()(std::size_t i) const { return small(i) ? rec[i].voxel_count : 0u; }
};

/// Drops instance i when it is small (is_small_record): dead, without a survivor.
struct drop_small_record {
  is_small_record small;
  view<instance_record> rec;
  DISC_HD void operator()(std::size_t i) const {
    if (!small(i)) return;
    rec[i].alive = 0;
    rec[i].parent = instance_record::none;
  }
};

/// Drops alive instances with fewer voxels or observations than the minimums; returns how many.
template <class P, class M>
std::size_t drop_small(const P& policy, instance_map<M>& map, std::uint32_t min_voxels,
                       std::uint32_t min_observations) {
  auto rec = map.records_storage();
  const std::size_t n = map.size();
  const is_small_record small{rec, min_voxels, min_observations};
  const std::size_t dropped =
      transform_reduce(policy, n, small_record_count{small}, std::size_t{0}, plus{});
  const std::size_t voxels =
      transform_reduce(policy, n, small_record_voxels{small, rec}, std::size_t{0}, plus{});
  for_each_index(policy, n, drop_small_record{small, rec});
  map.commit(n, map.heap_used(), map.alive_count() - dropped, map.voxel_count() - voxels);
  return dropped;
}

}  // namespace disc::detail

// Exact coverage of grid patches by the instance masks of a frame, in one pass over the pixels.
//
// Every pixel adds one to the (mask, patch) counter of each mask that contains it; counters are
// dense (masks x patches 32-bit integers, e.g. 50 x 4096 = 800 KB), incremented with integer
// atomics, so the result is deterministic and needs no sort. The nonzero counters are then
// compacted, in (mask, patch) order, into a CSR list per mask. Work is O(pixels + masks *
// patches), never masks x patches x pixels.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/atomic.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/copy.hpp>
#include <disc/core/detail/sorted_search.hpp>
#include <disc/core/functional.hpp>
#include <disc/core/fused.hpp>
#include <disc/core/sort.hpp>
#include <disc/features/patch_grid.hpp>

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>

namespace disc {

/// The instance masks of one H x W frame, in the memory of the policy that reads them: an
/// instance label image and/or a stack of binary masks. A pixel with label k > 0 belongs to mask
/// k - 1 only (the label image has priority); a pixel with label 0, or every pixel when `labels`
/// is empty, belongs to each binary mask whose byte there is nonzero.
struct mask_set {
  view<const std::int32_t> labels;  ///< H * W labels in [0, count], or empty
  view<const std::uint8_t> binary;  ///< count * H * W bytes (mask-major), or empty
  std::uint32_t count = 0;          ///< N, the number of masks
  std::uint32_t rows = 0;           ///< H
  std::uint32_t cols = 0;           ///< W

  [[nodiscard]] std::size_t pixel_count() const { return std::size_t{rows} * cols; }
};

/// The patches each mask touches, as CSR over masks: the entries of mask k are
/// [offsets[k], offsets[k+1]), ascending by patch; entry e says that `pixels[e]` pixels of patch
/// `patch[e]` lie inside the mask, i.e. a fraction `coverage[e]` of that patch's pixels.
template <memory_space M>
struct mask_coverage {
  buffer<std::uint32_t, M> offsets;  ///< count + 1 values
  buffer<std::uint32_t, M> patch;    ///< row-major patch index per entry
  buffer<std::uint32_t, M> pixels;   ///< mask pixels inside the patch per entry
  buffer<float, M> coverage;         ///< pixels / the patch's pixel count, in (0, 1]
  std::uint32_t count = 0;           ///< masks
  std::size_t entries = 0;           ///< valid entries (the buffers may be longer)
};

namespace detail {

/// Whether label l lies outside [0, n].
struct is_label_out_of_range {
  std::int32_t n;
  DISC_HD bool operator()(std::int32_t l) const { return l < 0 || l > n; }
};

/// Masks of the layout's image size, and a layout with patches.
inline void require_layout_match(const patch_layout& layout, const mask_set& masks,
                                 std::string_view where) {
  require(masks.rows == layout.image_rows && masks.cols == layout.image_cols, where,
          "masks are " + std::to_string(masks.rows) + " x " + std::to_string(masks.cols)
              + " but the grid covers " + std::to_string(layout.image_rows) + " x "
              + std::to_string(layout.image_cols) + " pixels");
  require(layout.patch_count() > 0, where, "the grid has no patches");
}

template <execution_policy P>
void validate_masks(const P& policy, const mask_set& masks, std::string_view where,
                    bool scan_labels = true) {
  const std::size_t hw = masks.pixel_count();
  require(masks.labels.empty() || masks.labels.size() == hw, where,
          "labels has " + std::to_string(masks.labels.size()) + " values but the frame has "
              + std::to_string(masks.rows) + " x " + std::to_string(masks.cols) + " pixels");
  require(masks.binary.empty() || masks.binary.size() == hw * masks.count, where,
          "binary has " + std::to_string(masks.binary.size()) + " bytes but "
              + std::to_string(masks.count) + " masks of " + std::to_string(hw)
              + " pixels were expected");
  require(masks.count == 0 || !masks.labels.empty() || !masks.binary.empty(), where,
          std::to_string(masks.count) + " masks but neither labels nor binary masks");
  detail::require_accessible(policy, masks.labels, where, "labels");
  detail::require_accessible(policy, masks.binary, where, "binary");
  if (masks.labels.empty() || !scan_labels) return;
  const auto n = static_cast<std::int32_t>(masks.count);
  const std::size_t bad = count_if(policy, masks.labels, is_label_out_of_range{n});
  require(bad == 0, where,
          std::to_string(bad) + " labels lie outside [0, " + std::to_string(n) + "]");
}

/// Counts pixel p in the (mask, patch) counter of its label's mask (label 0: none).
struct count_labelled_pixel {
  view<const std::int32_t> labels;
  view<std::uint32_t> cv;
  std::size_t patches;
  patch_layout layout;
  DISC_HD void operator()(std::size_t p) const {
    const std::int32_t l = labels[p];
    // A warp's pixels are mostly one mask's in a few patches: combined, one atomic a patch.
    if (l > 0)
      atomic_add_combined(cv[(std::size_t(l) - 1) * patches + layout.patch_of_pixel(p)], 1u);
  }
};

/// Counts byte e = mask * hw + p of the binary masks in its (mask, patch) counter, unless pixel p
/// has a label (which has priority).
struct count_binary_pixel {
  view<const std::int32_t> labels;
  view<const std::uint8_t> binary;
  view<std::uint32_t> cv;
  std::size_t hw, patches;
  patch_layout layout;
  DISC_HD void operator()(std::size_t e) const {
    const std::size_t p = e % hw;
    if (binary[e] != 0 && (labels.empty() || labels[p] == 0))
      atomic_add_combined(cv[(e / hw) * patches + layout.patch_of_pixel(p)], 1u);
  }
};

/// Writes coverage entry e (patch, pixels and fraction) from the nonzero counter key kv[e].
struct write_coverage_entry {
  view<const std::uint32_t> kv, ccv;
  view<std::uint32_t> pv, nv;
  view<float> fv;
  std::size_t patches;
  patch_layout layout;
  DISC_HD void operator()(std::size_t e) const {
    const std::uint32_t q = kv[e] % static_cast<std::uint32_t>(patches);
    pv[e] = q;
    nv[e] = ccv[kv[e]];
    fv[e] = static_cast<float>(nv[e]) / static_cast<float>(layout.patch_pixels(q));
  }
};

}  // namespace detail

/// The exact coverage of `layout`'s patches by every mask of `masks`. The frame must have the
/// layout's image size. Throws `disc::error` ("disc::mask_coverage: ...") on mismatched sizes,
/// labels outside [0, count], masks x patches >= 2^32, or allocation failure. Blocks.
template <execution_policy P>
mask_coverage<memory_space_t<P>> compute_coverage(const P& policy, const patch_layout& layout,
                                                  const mask_set& masks) {
  detail::require_layout_match(layout, masks, "disc::mask_coverage");
  detail::validate_masks(policy, masks, "disc::mask_coverage");
  return compute_coverage(policy, unchecked, layout, masks);
}

namespace detail {

/// compute_coverage up to its one read: the (mask, patch) counters and their nonzero keys, whose
/// number stays in device memory (`entries`, one value) until finish_coverage.
template <memory_space M>
struct pending_coverage {
  mask_coverage<M> out;
  patch_layout layout;
  buffer<std::uint32_t, M> counts, keys;
  buffer<std::int64_t, M> entries;
};

/// offsets[k] = the first coverage entry of mask k: the first key >= k * patches.
struct write_mask_entry_offset {
  view<const std::uint32_t> keys;
  std::uint32_t patches;
  view<std::uint32_t> offsets;
  DISC_HD void operator()(std::size_t k) const {
    offsets[k] = lower_index(keys, static_cast<std::uint32_t>(k) * patches);
  }
};

template <execution_policy P>
pending_coverage<memory_space_t<P>> coverage_unread(const P& policy, const patch_layout& layout,
                                                    const mask_set& masks) {
  constexpr const char* where = "disc::mask_coverage";
  using M = memory_space_t<P>;
  require_layout_match(layout, masks, where);
  validate_masks(policy, masks, where, /*scan_labels=*/false);
  const std::size_t patches = layout.patch_count();
  const std::size_t slots = patches * masks.count;
  require(slots < std::numeric_limits<std::uint32_t>::max(), where,
          "masks x patches must be < 2^32");
  pending_coverage<M> pc{{},
                         layout,
                         buffer<std::uint32_t, M>(policy, slots),
                         buffer<std::uint32_t, M>(policy, slots),
                         buffer<std::int64_t, M>(policy, 1)};
  pc.out.count = masks.count;
  pc.out.offsets = buffer<std::uint32_t, M>(policy, std::size_t{masks.count} + 1);
  fill(policy, pc.counts, std::uint32_t{0});
  const std::size_t hw = masks.pixel_count();
  if (!masks.labels.empty() && slots > 0)
    for_each_index(policy, hw,
                   count_labelled_pixel{masks.labels, pc.counts.view(), patches, layout});
  if (!masks.binary.empty() && slots > 0) {
    for_each_index(
        policy, masks.binary.size(),
        count_binary_pixel{masks.labels, masks.binary, pc.counts.view(), hw, patches, layout});
  }
  select_indices_into(policy, slots, pc.keys, is_nonzero_at<std::uint32_t>{pc.counts.view()},
                      pc.entries.view());
  return pc;
}

/// The coverage from its pending counters and their number of nonzero keys, read back.
template <execution_policy P>
mask_coverage<memory_space_t<P>> finish_coverage(const P& policy,
                                                 pending_coverage<memory_space_t<P>>& pc,
                                                 std::size_t entries) {
  using M = memory_space_t<P>;
  mask_coverage<M> out = std::move(pc.out);
  out.entries = entries;
  const auto kv = pc.keys.view().first(entries);
  const auto patches = static_cast<std::uint32_t>(pc.layout.patch_count());
  out.patch = buffer<std::uint32_t, M>(policy, entries);
  out.pixels = buffer<std::uint32_t, M>(policy, entries);
  out.coverage = buffer<float, M>(policy, entries);
  for_each_indices(
      policy,
      index_loop{out.offsets.size(), write_mask_entry_offset{kv, patches, out.offsets.view()}},
      index_loop{entries,
                 write_coverage_entry{kv, pc.counts.view(), out.patch.view(), out.pixels.view(),
                                      out.coverage.view(), patches, pc.layout}});
  return out;
}

}  // namespace detail

/// compute_coverage without the scan of the labels' range (see disc::unchecked_t).
template <execution_policy P>
mask_coverage<memory_space_t<P>> compute_coverage(const P& policy, unchecked_t,
                                                  const patch_layout& layout,
                                                  const mask_set& masks) {
  auto pc = detail::coverage_unread(policy, layout, masks);
  const auto [entries] = read_each(policy, pc.entries.view());
  return detail::finish_coverage(policy, pc, static_cast<std::size_t>(entries));
}

}  // namespace disc

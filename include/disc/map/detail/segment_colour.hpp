// The optional colour of a frame's segments: the mean RGB of each mask's pixels, from integer
// sums per mask (exact and order-free, so both backends agree bit for bit), with the mask's pixel
// count as the fusion weight, so larger views of an instance count for more.
#pragma once

#include <disc/core.hpp>
#include <disc/geometry/frame.hpp>

#include <cstdint>

namespace disc::detail {

/// Adds the colour of mask element e's pixel, and one pixel, to its mask's four sums (RGB, count).
struct add_mask_colour {
  frame_masks masks;
  view<const std::uint8_t> rgb;
  view<std::uint64_t> sums;
  DISC_HD void operator()(std::size_t e) const {
    std::size_t pixel = 0;
    const std::int64_t m = masks.mask_of(e, pixel);
    if (m < 0) return;
    const std::size_t at = static_cast<std::size_t>(m) * 4;
    for (std::size_t c = 0; c < 3; ++c)
      atomic_fetch_add(sums[at + c], std::uint64_t{rgb[pixel * 3 + c]});
    atomic_fetch_add(sums[at + 3], std::uint64_t{1});
  }
};

/// Segment node j's weight (its mask's pixels) and mean colour in [0, 1] from the mask's sums.
struct mean_mask_colour {
  view<const std::uint32_t> node_mask;
  view<std::uint64_t> sums;
  view<float> rows;
  view<float> weights;
  DISC_HD void operator()(std::size_t j) const {
    const std::size_t at = std::size_t{node_mask[j]} * 4;
    const std::uint64_t count = sums[at + 3];
    weights[j] = static_cast<float>(count);
    for (std::size_t c = 0; count > 0 && c < 3; ++c)
      rows[j * 3 + c] = static_cast<float>(double(sums[at + c]) / (255.0 * double(count)));
  }
};

/// Per segment node j (mask node_mask[j]): rows[3j..3j+2], its masks' mean colour in [0, 1], and
/// weights[j], the mask's pixels. Without a colour image (empty `rgb`) rows are 0 and weights 0,
/// which every weighted fusion treats as no observation.
template <class P, class M = memory_space_t<P>>
void segment_colours(const P& policy, const frame_masks& masks, view<const std::uint8_t> rgb,
                     view<const std::uint32_t> node_mask, buffer<float, M>& rows,
                     buffer<float, M>& weights) {
  const std::size_t n = node_mask.size();
  rows = buffer<float, M>(policy, n * 3);
  weights = buffer<float, M>(policy, n);
  fill(policy, rows, 0.0f);
  fill(policy, weights, 0.0f);
  if (rgb.empty() || n == 0) return;
  buffer<std::uint64_t, M> sums(policy, std::size_t{masks.count} * 4);
  fill(policy, sums, std::uint64_t{0});
  for_each_index(policy, masks.element_count(), add_mask_colour{masks, rgb, sums.view()});
  for_each_index(policy, n, mean_mask_colour{node_mask, sums.view(), rows.view(), weights.view()});
}

}  // namespace disc::detail

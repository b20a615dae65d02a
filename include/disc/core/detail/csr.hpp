// Compressed-row (CSR) segment offsets: validation of caller offsets and the segment of an
// element, shared by every per-segment stage.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/copy.hpp>
#include <disc/core/detail/sorted_search.hpp>
#include <disc/core/error.hpp>
#include <disc/core/numeric.hpp>
#include <disc/core/view.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace disc::detail {

/// The s with offsets[s] <= x < offsets[s + 1] (offsets nondecreasing, x < offsets.back()).
template <class T>
DISC_HD std::uint32_t segment_of(view<const T> offsets, std::int64_t x) {
  std::size_t lo = 0, hi = offsets.size();  // first entry > x
  while (lo < hi) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (static_cast<std::int64_t>(offsets[mid]) <= x)
      lo = mid + 1;
    else
      hi = mid;
  }
  return static_cast<std::uint32_t>(lo - 1);
}

/// Host copy of caller offsets, checked: n_segments + 1 entries, 0 first, nondecreasing, the
/// last equal to the element count n.
template <class P, class T>
std::vector<std::uint32_t> checked_offsets(const P& policy, view<T> offsets, std::size_t n,
                                           const char* where) {
  require(!offsets.empty(), where, "segment offsets need n_segments + 1 entries, got none");
  auto host = to_host(policy, offsets);
  std::vector<std::uint32_t> out(host.size());
  for (std::size_t s = 0; s < host.size(); ++s) {
    const auto v = static_cast<std::int64_t>(host[s]);
    const std::int64_t prev = s == 0 ? 0 : static_cast<std::int64_t>(host[s - 1]);
    require(s > 0 || v == 0, where, "segment offsets[0] must be 0, got " + std::to_string(v));
    require(v >= prev, where,
            "segment offsets must be nondecreasing, but entry " + std::to_string(s) + " is "
                + std::to_string(v) + " after " + std::to_string(prev));
    out[s] = static_cast<std::uint32_t>(v);
  }
  const auto last = static_cast<std::int64_t>(host.back());
  require(last == static_cast<std::int64_t>(n), where,
          "segment offsets must end at the element count " + std::to_string(n) + ", got "
              + std::to_string(last));
  return out;
}

/// Writes seg[i] = the segment of element i: the loop body of expand_segments.
struct write_segment_of {
  view<const std::uint32_t> offsets;
  view<std::uint32_t> seg;
  DISC_HD void operator()(std::size_t i) const {
    seg[i] = segment_of(offsets, static_cast<std::int64_t>(i));
  }
};

/// seg[i] = the segment of element i, for every element of the (checked) offsets.
template <class P>
void expand_segments(const P& policy, view<const std::uint32_t> offsets, view<std::uint32_t> seg) {
  for_each_index(policy, seg.size(), write_segment_of{offsets, seg});
}

/// Writes offsets[s] = the first element of ascending segment ids `seg` that is s or more.
struct write_sorted_offset {
  view<const std::uint32_t> seg;
  view<std::uint32_t> offsets;
  DISC_HD void operator()(std::size_t s) const {
    offsets[s] = lower_index(seg, static_cast<std::uint32_t>(s));
  }
};

/// The CSR offsets (segments + 1 entries) of elements sorted by segment id `seg`: a binary
/// search per offset, in one launch (no sequence of queries to write first).
template <class P>
void offsets_of_sorted(const P& policy, view<const std::uint32_t> seg,
                       view<std::uint32_t> offsets) {
  for_each_index(policy, offsets.size(), write_sorted_offset{seg, offsets});
}

/// Writes offsets[r] = size_of(r) for the n ranges and 0 after them: the sizes that
/// range_offsets scans.
template <class SizeOf>
struct write_range_size {
  std::size_t n;
  SizeOf size_of;
  view<std::uint32_t> offsets;
  DISC_HD void operator()(std::size_t r) const {
    offsets[r] = r < n ? static_cast<std::uint32_t>(size_of(r)) : 0u;
  }
};

/// Fills offsets (n + 1 entries) for n ranges of sizes size_of(r), for a caller that knows the
/// total: asynchronous.
template <class P, class SizeOf>
void range_offsets_known(const P& policy, std::size_t n, SizeOf size_of,
                         view<std::uint32_t> offsets) {
  for_each_index(policy, n + 1, write_range_size<SizeOf>{n, size_of, offsets});
  exclusive_scan(policy, offsets, offsets, 0u);
}

/// Fills offsets (n + 1 entries) for n ranges of sizes size_of(r) and returns their total.
/// Blocks for the total.
template <class P, class SizeOf>
std::size_t range_offsets(const P& policy, std::size_t n, SizeOf size_of,
                          view<std::uint32_t> offsets) {
  range_offsets_known(policy, n, size_of, offsets);
  return to_host(policy, offsets.subview(n, 1))[0];
}

/// Calls f(r, k, t) for the element t = offsets[r] + k: the loop body of
/// for_each_range_element, which finds the range r of each t.
template <class F>
struct call_with_range_element {
  view<const std::uint32_t> offsets;
  F f;
  DISC_HD void operator()(std::size_t t) const {
    const std::uint32_t r = segment_of(offsets, static_cast<std::int64_t>(t));
    f(r, static_cast<std::uint32_t>(t - offsets[r]), t);
  }
};

/// Calls f(r, k, t) for element k of range r, t = offsets[r] + k, for every element of the
/// ranges (one thread per element, so long ranges spread over the machine).
template <class P, class F>
void for_each_range_element(const P& policy, view<const std::uint32_t> offsets, std::size_t total,
                            F f) {
  for_each_index(policy, total, call_with_range_element<F>{offsets, f});
}

}  // namespace disc::detail

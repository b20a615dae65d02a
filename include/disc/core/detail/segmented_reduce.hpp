// Segmented reductions: one value per CSR segment (or per row of a dense matrix). On CUDA, CUB's
// segmented reduction gives each segment a block (a thread per segment would leave a frame's 50
// masks on 50 threads that each walk thousands of elements) and reads nothing back, so the host
// does not wait. On the host, where a thread per segment is the cache-friendly order, the
// segments are reduced one per loop iteration.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/detail/csr.hpp>
#include <disc/core/detail/thrust_policy.hpp>
#include <disc/core/detail/value_calls.hpp>
#include <disc/core/numeric.hpp>

#include <thrust/iterator/counting_iterator.h>
#include <thrust/iterator/transform_iterator.h>

#include <cstddef>
#include <cstdint>

#if DISC_HAS_CUDA
#include <cub/device/device_segmented_reduce.cuh>
#endif

namespace disc::detail {

/// f(b) op f(b + 1) op ... op f(e - 1) in T, left to right, for b < e: one thread's reduction of a
/// short range, the same additions in the same order on both backends.
template <class T, class F, class Op>
DISC_HD T fold_range(std::size_t b, std::size_t e, F f, Op op) {
  T acc = f(b);
  for (std::size_t i = b + 1; i < e; ++i)
    acc = op(acc, f(i));
  return acc;
}

/// out[s] = the op-reduction of f(i) over [begin(s), end(s)), or `empty`: one segment per
/// iteration, the host's form of the reductions below.
template <class Bounds, class F, class T, class Op>
struct reduce_each_segment {
  Bounds bounds;
  F f;
  view<T> out;
  T empty;
  Op op;
  DISC_HD void operator()(std::size_t s) const {
    const std::size_t b = bounds.begin(s), e = bounds.end(s);
    out[s] = b == e ? empty : fold_range<T>(b, e, f, op);
  }
};

/// Segment s of CSR offsets.
struct csr_bounds {
  view<const std::uint32_t> offsets;
  DISC_HD std::size_t begin(std::size_t s) const { return offsets[s]; }
  DISC_HD std::size_t end(std::size_t s) const { return offsets[s + 1]; }
};

/// Row s of a row-major matrix with `cols` columns.
struct row_bounds {
  std::size_t cols;
  DISC_HD std::size_t begin(std::size_t s) const { return s * cols; }
  DISC_HD std::size_t end(std::size_t s) const { return (s + 1) * cols; }
};

/// Segment s = [begin[s], begin[s] + count[s]).
struct span_bounds {
  view<const std::uint32_t> first, count;
  DISC_HD std::size_t begin(std::size_t s) const { return first[s]; }
  DISC_HD std::size_t end(std::size_t s) const { return std::size_t{first[s]} + count[s]; }
};

/// The end offset of span s (CUB's end-offset iterator, through a transform iterator).
struct span_end {
  span_bounds spans;
  DISC_HD std::size_t operator()(std::size_t s) const { return spans.end(s); }
};

/// The first element of row s of a row-major matrix with `cols` columns (CUB's segment offsets).
struct row_start {
  std::size_t cols;
  DISC_HD std::size_t operator()(std::size_t s) const { return s * cols; }
};

#if DISC_HAS_CUDA
/// out[s] = op over f(i), i in [begin[s], end[s]), seeded with `init`, for the out.size()
/// segments: one CUB segmented reduction, no value read back, so the stream is not waited on.
template <class F, class T, class Op, class Begin, class End>
void segmented_reduce(const cuda& policy, F f, view<T> out, T init, Op op, Begin begin, End end) {
  const thrust::counting_iterator<std::size_t> first(0);
  const auto values = thrust::make_transform_iterator(first, f);
  cub_run(policy, "disc::reduce_segments", "cub::DeviceSegmentedReduce::Reduce", 0,
          [&](void* temp, std::size_t& bytes, unsigned char*) {
            return cub::DeviceSegmentedReduce::Reduce(temp, bytes, values, out.data(),
                                                      static_cast<std::int64_t>(out.size()), begin,
                                                      end, op, init, policy.stream());
          });
}
#endif

/// out[s] = the op-reduction of f(i) over segment s, i in [offsets[s], offsets[s + 1]), or
/// `empty` for a segment without elements; `empty` must be op's identity (CUDA seeds every
/// segment with it). offsets holds out.size() + 1 nondecreasing values (the caller's invariant;
/// not checked). Asynchronous.
template <class P, class F, class T, class Op = plus>
void reduce_segments(const P& policy, view<const std::uint32_t> offsets, F f, view<T> out,
                     T empty = T{}, Op op = {}) {
  if (out.empty()) return;
  if constexpr (!is_cuda_policy_v<P>) {
    for_each_index(policy, out.size(),
                   reduce_each_segment<csr_bounds, F, T, Op>{{offsets}, f, out, empty, op});
  } else {
    segmented_reduce(policy, f, out, empty, op, offsets.data(), offsets.data() + 1);
  }
}

/// out[s] = the op-reduction of f(i) over i in [first[s], first[s] + count[s]) (spans may
/// overlap or leave gaps), or `empty` for an empty span; `empty` must be op's identity.
/// Asynchronous.
template <class P, class F, class T, class Op = plus>
void reduce_spans(const P& policy, view<const std::uint32_t> first, view<const std::uint32_t> count,
                  F f, view<T> out, T empty = T{}, Op op = {}) {
  if (out.empty()) return;
  const span_bounds spans{first, count};
  if constexpr (!is_cuda_policy_v<P>) {
    for_each_index(policy, out.size(),
                   reduce_each_segment<span_bounds, F, T, Op>{spans, f, out, empty, op});
  } else {
    const auto ends =
        thrust::make_transform_iterator(thrust::counting_iterator<std::size_t>(0), span_end{spans});
    segmented_reduce(policy, f, out, empty, op, first.data(), ends);
  }
}

/// out[r] = the op-reduction of f(r * cols + c) over c in [0, cols), for the out.size() rows of
/// a row-major matrix; `empty` for every row when cols is 0. `empty` must be op's identity.
/// Asynchronous.
template <class P, class F, class T, class Op = plus>
void reduce_rows(const P& policy, std::size_t cols, F f, view<T> out, T empty = T{}, Op op = {}) {
  if (cols == 0 || out.empty()) {
    fill(policy, out, empty);
    return;
  }
  if constexpr (!is_cuda_policy_v<P>) {
    for_each_index(policy, out.size(),
                   reduce_each_segment<row_bounds, F, T, Op>{{cols}, f, out, empty, op});
  } else {
    const auto starts =
        thrust::make_transform_iterator(thrust::counting_iterator<std::size_t>(0), row_start{cols});
    segmented_reduce(policy, f, out, empty, op, starts, starts + 1);
  }
}

/// Elements per partial sum of chunked_partial_sums: loops short enough that the chunks of the
/// longest segment finish with the rest.
inline constexpr std::size_t column_chunk = 32;

/// chunks[s] = the chunks of segment s, 0 for the entry past the last (scanned into offsets).
template <class Bounds>
struct write_chunk_count {
  Bounds bounds;
  std::size_t segments;
  view<std::uint32_t> chunks;
  DISC_HD void operator()(std::size_t s) const {
    chunks[s] = s < segments ? static_cast<std::uint32_t>(
                    (bounds.end(s) - bounds.begin(s) + column_chunk - 1) / column_chunk)
                             : 0u;
  }
};

/// partial[j * columns + c] = the sum of term(s, i, c) over chunk j's elements i, in element
/// order; chunk j is the (j - offsets[s])-th of segment s. Threads past the last chunk do nothing
/// (the partial buffer is sized by a bound, so no count goes back to the host).
template <class Bounds, class Term>
struct write_chunk_partial {
  Bounds bounds;
  view<const std::uint32_t> offsets;
  Term term;
  std::size_t columns;
  view<float> partial;
  DISC_HD void operator()(std::size_t i) const {
    const std::size_t j = i / columns, c = i % columns;
    if (j >= offsets[offsets.size() - 1]) return;
    const std::uint32_t s = segment_of(offsets, static_cast<std::int64_t>(j));
    const std::size_t b = bounds.begin(s) + (j - offsets[s]) * column_chunk;
    const std::size_t e = b + column_chunk < bounds.end(s) ? b + column_chunk : bounds.end(s);
    float sum = 0.0f;
    for (std::size_t t = b; t < e; ++t)
      sum += term(s, t, c);
    partial[i] = sum;
  }
};

/// Partial sums over chunks of segments, by column (chunked_partial_sums).
template <memory_space M>
struct chunk_sums {
  buffer<std::uint32_t, M> offsets;  ///< segments + 1: the chunks of segment s start at offsets[s]
  buffer<float, M> partial;          ///< chunk x columns
  std::size_t columns = 0;
};

/// The device-callable view of chunk_sums: column totals per segment.
struct chunk_sums_ref {
  view<const std::uint32_t> offsets;
  view<const float> partial;
  std::size_t columns;
  /// The sum of column c over segment s: its chunks' partial sums, in chunk order.
  DISC_HD float total(std::size_t s, std::size_t c) const {
    float sum = 0.0f;
    for (std::uint32_t j = offsets[s]; j < offsets[s + 1]; ++j)
      sum += partial[std::size_t{j} * columns + c];
    return sum;
  }
};

template <memory_space M>
chunk_sums_ref ref(const chunk_sums<M>& c) {
  return {c.offsets.view(), c.partial.view(), c.columns};
}

/// Per-column sums of term(s, i, c) over the elements i of each of `segments` segments
/// (bounds.begin(s) to bounds.end(s), `total` elements in all), as partial sums over chunks of
/// column_chunk elements; ref(result).total(s, c) adds a segment's chunks. One thread per
/// (segment, column) would leave a frame's longest segment to a few long threads; here every
/// thread walks at most column_chunk elements. The additions have a fixed order, the same on
/// both backends. Does not block.
template <class P, class Bounds, class Term>
chunk_sums<memory_space_t<P>> chunked_partial_sums(const P& policy, Bounds bounds,
                                                   std::size_t segments, std::size_t total,
                                                   std::size_t columns, Term term) {
  using M = memory_space_t<P>;
  const std::size_t bound = total / column_chunk + segments;  // chunks, at most
  chunk_sums<M> out{buffer<std::uint32_t, M>(policy, segments + 1),
                    buffer<float, M>(policy, bound * columns), columns};
  for_each_index(policy, segments + 1,
                 write_chunk_count<Bounds>{bounds, segments, out.offsets.view()});
  exclusive_scan(policy, out.offsets, out.offsets, 0u);
  for_each_index(policy, bound * columns,
                 write_chunk_partial<Bounds, Term>{bounds, out.offsets.view(), term, columns,
                                                   out.partial.view()});
  return out;
}

}  // namespace disc::detail

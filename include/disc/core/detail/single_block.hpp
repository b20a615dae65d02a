// One-block scans and compactions of short inputs on CUDA. A CUB device-wide scan or selection
// is two launches (its tile states' initialisation, then the sweep) behind a size query and a
// temporary allocation, and through Thrust a scan adds its own dispatch. A mapping frame makes
// about thirty of them over a few hundred to a few thousand elements (segments, pairs, nodes,
// instances), where the CPU's enqueueing, not the GPU, bounds the frame: one block that walks
// the input in tiles, carrying the running prefix from tile to tile, does the same work in one
// launch (bench/core/single_block.cpp, docs/benchmarks.md). Results are those of the
// device-wide calls: scans combine elements in order (non-commutative operators are fine),
// selections keep order.
#pragma once

#include <disc/core/config.hpp>

#if DISC_HAS_CUDA
#include <disc/core/error.hpp>

#include <cub/block/block_scan.cuh>

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <type_traits>

namespace disc::detail {

inline constexpr int single_block_threads = 512;
inline constexpr int single_block_items = 8;
inline constexpr std::size_t single_block_tile =
    std::size_t{single_block_threads} * single_block_items;
/// Inputs of at most this many elements take the one-block path: four tiles, a few
/// microseconds of one block, less than a device-wide call's second launch costs the CPU.
inline constexpr std::size_t single_block_limit = 4 * single_block_tile;

/// Whether a scan or selection of n values of type T takes the one-block path (T lives in
/// registers).
template <class T>
constexpr bool single_block_fits(std::size_t n) {
  return n <= single_block_limit && sizeof(T) <= 16 && std::is_trivially_copyable_v<T>;
}

/// Scans take the one-block path up to two tiles only: a thread's blocked loads are not
/// coalesced, and at four tiles one block took 15.9 us where CUB's two launches took 8.9
/// (docs/benchmarks.md, session 22); DBSCAN's numbering waited for two such scans a frame.
inline constexpr std::size_t single_block_scan_limit = 2 * single_block_tile;

template <class T>
constexpr bool single_block_scan_fits(std::size_t n) {
  return n <= single_block_scan_limit && single_block_fits<T>(n);
}

/// The scan of [in, in + n) into out (which may be in), in tiles of one block. Exclusive scans
/// start from init; inclusive ones ignore it. Padding past n repeats in[n - 1]: it only reaches
/// outputs past n and the last tile's aggregate, neither of which is used.
template <bool Exclusive, class In, class Out, class T, class Op>
__global__ void __launch_bounds__(single_block_threads)
    single_block_scan_kernel(In in, Out out, std::size_t n, T init, Op op) {
  using block_scan = cub::BlockScan<T, single_block_threads>;
  __shared__ typename block_scan::TempStorage temp;
  T carry = init;
  bool has_carry = Exclusive;
  for (std::size_t base = 0; base < n; base += single_block_tile) {
    const std::size_t first = base + std::size_t{threadIdx.x} * single_block_items;
    T items[single_block_items];
    for (int k = 0; k < single_block_items; ++k)
      items[k] = static_cast<T>(in[first + k < n ? first + k : n - 1]);
    T aggregate;
    if constexpr (Exclusive)
      block_scan(temp).ExclusiveScan(items, items, op, aggregate);  // items[0] of thread 0 unset
    else
      block_scan(temp).InclusiveScan(items, items, op, aggregate);
    for (int k = 0; k < single_block_items; ++k) {
      if (first + k >= n) break;
      const bool tile_first = Exclusive && threadIdx.x == 0 && k == 0;
      out[first + k] = tile_first ? carry : has_carry ? op(carry, items[k]) : items[k];
    }
    carry = has_carry ? op(carry, aggregate) : aggregate;
    has_carry = true;
    __syncthreads();  // the next tile reuses temp
  }
}

/// A selection's input: element i's value, and whether it is kept.
template <class It, class Pred>
struct select_if_source {
  It first;
  Pred pred;
  template <class V>
  DISC_DEVICE bool operator()(std::size_t i, V& v) const {
    v = first[i];
    return pred(v);
  }
};

/// A flagged selection's input: element i is kept where pred(flags[i]).
template <class It, class Flags, class Pred>
struct select_flagged_source {
  It first;
  Flags flags;
  Pred pred;
  template <class V>
  DISC_DEVICE bool operator()(std::size_t i, V& v) const {
    if (!pred(flags[i])) return false;
    v = first[i];
    return true;
  }
};

/// Writes the kept values of [0, n) in order to out and, unless null, their count to count[0].
template <class V, class Source, class Out>
__global__ void __launch_bounds__(single_block_threads)
    single_block_select_kernel(Source src, std::size_t n, Out out, std::int64_t* count) {
  using block_scan = cub::BlockScan<std::uint32_t, single_block_threads>;
  __shared__ typename block_scan::TempStorage temp;
  std::uint32_t kept = 0;
  for (std::size_t base = 0; base < n; base += single_block_tile) {
    const std::size_t first = base + std::size_t{threadIdx.x} * single_block_items;
    V values[single_block_items];
    std::uint32_t slot[single_block_items];
    bool keep[single_block_items];
    for (int k = 0; k < single_block_items; ++k) {
      keep[k] = first + k < n && src(first + k, values[k]);
      slot[k] = keep[k] ? 1u : 0u;
    }
    std::uint32_t tile_kept;
    block_scan(temp).ExclusiveSum(slot, slot, tile_kept);
    for (int k = 0; k < single_block_items; ++k)
      if (keep[k]) out[kept + slot[k]] = values[k];
    kept += tile_kept;
    __syncthreads();
  }
  if (count != nullptr && threadIdx.x == 0) *count = kept;
}

template <bool Exclusive, class In, class Out, class T, class Op>
void single_block_scan(cudaStream_t stream, std::string_view where, In in, Out out, std::size_t n,
                       T init, Op op) {
  single_block_scan_kernel<Exclusive><<<1, single_block_threads, 0, stream>>>(in, out, n, init, op);
  check_cuda(cudaGetLastError(), where, "kernel launch");
}

template <class V, class Source, class Out>
void single_block_select(cudaStream_t stream, std::string_view where, Source src, std::size_t n,
                         Out out, std::int64_t* count) {
  single_block_select_kernel<V><<<1, single_block_threads, 0, stream>>>(src, n, out, count);
  check_cuda(cudaGetLastError(), where, "kernel launch");
}

}  // namespace disc::detail
#endif

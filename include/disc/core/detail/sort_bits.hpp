// Stable radix sorts over the low bits of unsigned keys that are built to fit a known width
// (frame-local voxel codes, segment indices, ranks, ids). A radix sort makes one pass per 8 key
// bits, so a 64-bit sort makes 8 passes (a kernel and a memset each on CUDA) where a key built
// from a 10-bit segment and a 24-bit code needs 5, and a segment index one.
//
// Precondition, which the callers meet by construction: every key is below 2^bits. Then the
// order is exactly that of a full stable sort, which is what the host runs; CUDA calls CUB with
// the bit range (only the listed bits are read).
#pragma once

#include <disc/core/buffer.hpp>
#include <disc/core/sort.hpp>

#include <algorithm>
#include <bit>
#include <concepts>
#include <cstdint>
#include <string_view>
#include <utility>

#if DISC_HAS_CUDA
#include <cub/device/device_radix_sort.cuh>
#endif

namespace disc::detail {

/// The key width that holds every key <= max_key (at least 1 bit).
constexpr int key_bits_for(std::uint64_t max_key) {
  return std::max(1, static_cast<int>(std::bit_width(max_key)));
}

// The sorts take whole buffers: on CUDA, CUB leaves the result in its alternate buffer after an
// odd number of passes (and always from its single-tile path, which small sorts take), and the
// alternate then takes the buffer's place. That is a swap where a device-to-device copy was: a
// frame made some fifteen of them. So views of a sorted buffer taken before the sort are stale.

template <std::unsigned_integral K, class V>
void sort_by_key_bits(const host& policy, buffer<K, host_memory>& keys,
                      buffer<V, host_memory>& values, int) {
  sort_by_key(policy, keys.view(), values.view());
}

template <std::unsigned_integral K>
void sort_bits(const host& policy, buffer<K, host_memory>& keys, int) {
  sort(policy, keys.view());
}

#if DISC_HAS_CUDA
/// Runs `run(temp, temp_bytes)` (a CUB radix sort over double buffers) with its temporaries from
/// the policy's memory.
template <class Run>
void cub_radix_sort(const cuda& policy, std::string_view call, Run run) {
  constexpr std::string_view where = "disc::detail::sort_bits";
  std::size_t temp_bytes = 0;
  check_cuda(run(nullptr, temp_bytes), where, call);
  buffer<unsigned char, device_memory> temp(policy, temp_bytes);
  check_cuda(run(temp.data(), temp_bytes), where, call);
}

/// A CUB double buffer over a buffer's storage and a fresh alternate of its size; `settle` leaves
/// the buffer owning whichever of the two holds the result.
template <class T>
struct double_buffer {
  buffer<T, device_memory>& data;
  buffer<T, device_memory> alternate;
  cub::DoubleBuffer<T> db;
  double_buffer(const cuda& policy, buffer<T, device_memory>& d)
      : data(d), alternate(policy, d.size()), db(d.data(), alternate.data()) {}
  void settle() {
    if (db.selector != 0) std::swap(data, alternate);
  }
};

template <std::unsigned_integral K, class V>
void sort_by_key_bits(const cuda& policy, buffer<K, device_memory>& keys,
                      buffer<V, device_memory>& values, int bits) {
  require_equal_sizes(keys.size(), values.size(), "disc::detail::sort_by_key_bits", "keys",
                      "values");
  if (keys.size() < 2) return;
  double_buffer<K> k(policy, keys);
  double_buffer<V> v(policy, values);
  cub_radix_sort(policy, "cub::DeviceRadixSort::SortPairs", [&](void* temp, std::size_t& bytes) {
    return cub::DeviceRadixSort::SortPairs(temp, bytes, k.db, v.db, keys.size(), 0, bits,
                                           policy.stream());
  });
  k.settle();
  v.settle();
}

template <std::unsigned_integral K>
void sort_bits(const cuda& policy, buffer<K, device_memory>& keys, int bits) {
  if (keys.size() < 2) return;
  double_buffer<K> k(policy, keys);
  cub_radix_sort(policy, "cub::DeviceRadixSort::SortKeys", [&](void* temp, std::size_t& bytes) {
    return cub::DeviceRadixSort::SortKeys(temp, bytes, k.db, keys.size(), 0, bits, policy.stream());
  });
  k.settle();
}
#endif

}  // namespace disc::detail

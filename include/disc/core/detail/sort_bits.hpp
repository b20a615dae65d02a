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

#if DISC_HAS_CUDA
#include <cub/device/device_radix_sort.cuh>
#endif

namespace disc::detail {

/// The key width that holds every key <= max_key (at least 1 bit).
constexpr int key_bits_for(std::uint64_t max_key) {
  return std::max(1, static_cast<int>(std::bit_width(max_key)));
}

template <std::unsigned_integral K, class V>
void sort_by_key_bits(const host& policy, view<K> keys, view<V> values, int) {
  sort_by_key(policy, keys, values);
}

template <std::unsigned_integral K>
void sort_bits(const host& policy, view<K> keys, int) {
  sort(policy, keys);
}

/// sort_by_key_bits for a caller that needs only the values in key order: the keys are scratch,
/// left in an unspecified order (on CUDA a sort of an odd number of passes copies back only the
/// values).
template <std::unsigned_integral K, class V>
void sort_values_by_key_bits(const host& policy, view<K> keys, view<V> values, int bits) {
  sort_by_key_bits(policy, keys, values, bits);
}

#if DISC_HAS_CUDA
/// Runs `run(temp, temp_bytes)` (a CUB radix sort over double buffers) with its temporaries from
/// the policy's memory, then copies each buffer whose result landed in its alternate back.
template <class Run, class... Buffers>
void cub_radix_sort(const cuda& policy, std::string_view call, Run run, Buffers&... b) {
  constexpr std::string_view where = "disc::detail::sort_bits";
  std::size_t temp_bytes = 0;
  check_cuda(run(nullptr, temp_bytes), where, call);
  buffer<unsigned char, device_memory> temp(policy, temp_bytes);
  check_cuda(run(temp.data(), temp_bytes), where, call);
  auto copy_back = [&](auto& d) {
    if (d.db.selector == 0 || d.bytes == 0) return;
    check_cuda(cudaMemcpyAsync(d.db.d_buffers[0], d.db.d_buffers[1], d.bytes,
                               cudaMemcpyDeviceToDevice, policy.stream()),
               where, "cudaMemcpyAsync");
  };
  (copy_back(b), ...);
}

/// A CUB double buffer over `data` and a fresh alternate of the same size.
template <class T>
struct double_buffer {
  buffer<T, device_memory> alternate;
  cub::DoubleBuffer<T> db;
  std::size_t bytes;
  double_buffer(const cuda& policy, view<T> data)
      : alternate(policy, data.size()),
        db(data.data(), alternate.data()),
        bytes(data.size() * sizeof(T)) {}
};

/// The CUB pair sort behind sort_by_key_bits; copies the keys back too when `keep_keys`.
template <std::unsigned_integral K, class V>
void cub_sort_pairs(const cuda& policy, view<K> keys, view<V> values, int bits, bool keep_keys) {
  require_equal_sizes(keys.size(), values.size(), "disc::detail::sort_by_key_bits", "keys",
                      "values");
  if (keys.size() < 2) return;
  double_buffer<K> k(policy, keys);
  double_buffer<V> v(policy, values);
  if (!keep_keys) k.bytes = 0;  // nothing to copy back
  cub_radix_sort(
      policy, "cub::DeviceRadixSort::SortPairs",
      [&](void* temp, std::size_t& bytes) {
        return cub::DeviceRadixSort::SortPairs(temp, bytes, k.db, v.db, keys.size(), 0, bits,
                                               policy.stream());
      },
      k, v);
}

template <std::unsigned_integral K, class V>
void sort_by_key_bits(const cuda& policy, view<K> keys, view<V> values, int bits) {
  cub_sort_pairs(policy, keys, values, bits, true);
}

template <std::unsigned_integral K, class V>
void sort_values_by_key_bits(const cuda& policy, view<K> keys, view<V> values, int bits) {
  cub_sort_pairs(policy, keys, values, bits, false);
}

template <std::unsigned_integral K>
void sort_bits(const cuda& policy, view<K> keys, int bits) {
  if (keys.size() < 2) return;
  double_buffer<K> k(policy, keys);
  cub_radix_sort(
      policy, "cub::DeviceRadixSort::SortKeys",
      [&](void* temp, std::size_t& bytes) {
        return cub::DeviceRadixSort::SortKeys(temp, bytes, k.db, keys.size(), 0, bits,
                                              policy.stream());
      },
      k);
}
#endif

}  // namespace disc::detail

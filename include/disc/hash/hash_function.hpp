// Key and value concepts of disc's hash tables, and the default hash function.
#pragma once

#include <disc/core/config.hpp>

#include <cstdint>
#include <cstring>
#include <type_traits>

namespace disc {

/// A hash-table key: 4 or 8 bytes compared bit by bit (so every bit must take part in equality:
/// no padding). Integers, disc::voxel_key and small structs qualify.
template <class K>
concept hash_key = std::is_trivially_copyable_v<K> &&(sizeof(K) == 4 || sizeof(K) == 8)
                   && std::has_unique_object_representations_v<K>;

/// A hash-table value: any trivially copyable type of 4 or 8 bytes (updated with 4/8-byte atomics).
template <class V>
concept hash_value = std::is_trivially_copyable_v<V> &&(sizeof(V) == 4 || sizeof(V) == 8);

namespace detail {

template <class T>
using bits_t = std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>;

/// The object representation of a key or value as an unsigned integer of the same size.
template <class T>
DISC_HD inline bits_t<T> to_bits(const T& x) {
  bits_t<T> b;
  std::memcpy(&b, &x, sizeof(T));
  return b;
}
template <class T>
DISC_HD inline T from_bits(bits_t<T> b) {
  T x;
  std::memcpy(static_cast<void*>(&x), &b, sizeof(T));  // T may have member initialisers
  return x;
}
template <class T>
DISC_HD inline bool bit_equal(const T& a, const T& b) {
  return to_bits(a) == to_bits(b);
}

}  // namespace detail

/// MurmurHash3's 64-bit finaliser over the key's bits: every input bit flips each output bit with
/// probability close to 1/2, so structured keys (packed voxel coordinates on planes, lines or dense
/// cubes, sequential integers) spread evenly over a power-of-two table. Linear probing takes the
/// low bits, double hashing also the high bits.
struct murmur_hash {
  template <hash_key K>
  DISC_HD std::uint64_t operator()(const K& key) const {
    std::uint64_t h = detail::to_bits(key);
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdull;
    h ^= h >> 33;
    h *= 0xc4ceb9fe1a85ec53ull;
    h ^= h >> 33;
    return h;
  }
};

}  // namespace disc

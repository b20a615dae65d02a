// disc::hash_map_ref: the trivially copyable device/host view of a disc::hash_map.
#pragma once

#include <disc/core/atomic.hpp>
#include <disc/core/functional.hpp>
#include <disc/hash/hash_function.hpp>
#include <disc/hash/probing.hpp>

#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace disc {

/// The reserved bit patterns of a table. Three keys are reserved: `empty_key` marks a free slot,
/// `erased_key` a tombstone and `locked_key` a slot whose value is being written; none of them may
/// be inserted. `empty_value` is what a lookup of a missing key returns.
template <hash_key K, hash_value V>
struct hash_map_sentinels {
  K empty_key = detail::from_bits<K>(~detail::bits_t<K>(0));
  K erased_key = detail::from_bits<K>(~detail::bits_t<K>(0) - 1);
  K locked_key = detail::from_bits<K>(~detail::bits_t<K>(0) - 2);
  V empty_value = detail::from_bits<V>(~detail::bits_t<V>(0));

  DISC_HD bool is_reserved(const K& k) const {
    return detail::bit_equal(k, empty_key) || detail::bit_equal(k, erased_key)
           || detail::bit_equal(k, locked_key);
  }
};

namespace detail {
template <class K, class V>
inline constexpr std::size_t slot_alignment = sizeof(K) + sizeof(V) <= 8 ? 8 : 16;
}  // namespace detail

/// One slot: key and value side by side, so a probe that hits reads its value from the same
/// 32-byte sector.
template <hash_key K, hash_value V>
struct alignas(detail::slot_alignment<K, V>) hash_slot {
  K key;
  V value;
};

/// Outcome of a single-key insert through a ref.
enum class insert_status : std::uint8_t {
  inserted,  ///< the key was new and now holds the given value (or a fresh index)
  present,   ///< the key was already there (insert kept its value; insert_or_apply updated it)
  full       ///< no free slot: reserve() capacity before inserting from kernels
};

/// A non-owning view of a hash_map's slots, callable in kernels and in `for_each_index` bodies on
/// both backends; all operations are lock-free except that a reader meeting a slot whose value is
/// being written (a `locked_key` slot) waits for that one write. A ref is invalidated by any bulk
/// call that may grow or rehash the table (insert*, reserve, rehash, clear).
template <hash_key K, hash_value V, class Hash = murmur_hash, class Probing = linear_probing>
class hash_map_ref {
 public:
  using slot_type = hash_slot<K, V>;

  hash_map_ref() = default;
  DISC_HD hash_map_ref(slot_type* slots, std::size_t capacity, hash_map_sentinels<K, V> sentinels,
                       std::uint64_t* counters, Hash hash = {})
      : slots_(slots),
        capacity_(capacity),
        sentinels_(sentinels),
        counters_(counters),
        hash_(hash) {}

  DISC_HD std::size_t capacity() const { return capacity_; }
  DISC_HD const hash_map_sentinels<K, V>& sentinels() const { return sentinels_; }

  /// The value of `key`, or `sentinels().empty_value` when absent.
  DISC_HD V find(const K& key) const {
    const slot_type* s = locate(key);
    return s ? atomic_load(const_cast<slot_type*>(s)->value) : sentinels_.empty_value;
  }
  DISC_HD bool contains(const K& key) const { return locate(key) != nullptr; }

  /// Hints the CPU to fetch the home slot of `key` (nothing on the device, whose many threads in
  /// flight hide memory latency already). Bulk calls prefetch a few keys ahead: a table beyond
  /// the CPU caches is otherwise probed one cache miss at a time.
  DISC_HD void prefetch(const K& key) const {
#if !defined(__CUDA_ARCH__)
    if (capacity_ != 0) {
      __builtin_prefetch(&slots_[Probing::start(hash_(key), capacity_ - 1).position]);
    }
#else
    (void)key;
#endif
  }

  /// find for callers that know no thread writes the table meanwhile (bulk find and contains run
  /// in calls of their own): whole slots are read with plain loads, which L1 can serve, rather
  /// than with atomics that go to L2.
  DISC_HD V find_unsynchronized(const K& key) const {
    if (capacity_ == 0) return sentinels_.empty_value;
    probe_sequence p = Probing::start(hash_(key), capacity_ - 1);
    for (std::size_t i = 0; i < capacity_; ++i, p.advance()) {
      const slot_type s = slots_[p.position];
      if (detail::bit_equal(s.key, key)) return s.value;
      if (detail::bit_equal(s.key, sentinels_.empty_key)) break;
    }
    return sentinels_.empty_value;
  }
  DISC_HD bool contains_unsynchronized(const K& key) const {
    return locate_unsynchronized(key);
  }

  /// Inserts (key, value) unless the key is present (then its value is kept).
  DISC_HD insert_status insert(const K& key, const V& value) const {
    return counted(insert_uncounted(key, value));
  }
  /// Inserts (key, value), or when the key is present replaces its value v by op(v, value)
  /// atomically. `op` must be associative and commutative for a result independent of order.
  template <class Op>
  DISC_HD insert_status insert_or_apply(const K& key, const V& value, Op op) const {
    return counted(insert_or_apply_uncounted(key, value, op));
  }
  /// Index mode: a new key takes the next dense index (0, 1, 2, ... from the table's counter);
  /// returns the key's index, new or existing. Requires an unsigned integral V.
  DISC_HD V insert_index(const K& key, insert_status* status = nullptr) const {
    V index{};
    insert_status st = counted(insert_index_uncounted(key, index));
    if (status) *status = st;
    return index;
  }
  /// Replaces the key by a tombstone; false when it was absent.
  DISC_HD bool erase(const K& key) const {
    bool erased = erase_uncounted(key);
    if (erased) {
      atomic_fetch_add(counters_[0], ~std::uint64_t(0));  // size - 1
      atomic_fetch_add(counters_[1], std::uint64_t(1));
    }
    return erased;
  }

  // The *_uncounted forms leave the size counters alone; bulk calls count with a reduction
  // instead of one contended atomic per key.
  DISC_HD insert_status insert_uncounted(const K& key, const V& value) const {
    return probe_insert(
        key, [&](slot_type& s) { s.value = value; }, [](slot_type&) {});
  }
  template <class Op>
  DISC_HD insert_status insert_or_apply_uncounted(const K& key, const V& value, Op op) const {
    return probe_insert(
        key, [&](slot_type& s) { s.value = value; },
        [&](slot_type& s) { apply_atomic(s.value, value, op); });
  }
  DISC_HD insert_status insert_index_uncounted(const K& key, V& index) const {
    static_assert(std::is_unsigned_v<V>, "index mode needs an unsigned integral value type");
    return probe_insert(
        key,
        [&](slot_type& s) {
          index = static_cast<V>(atomic_fetch_add(counters_[2], std::uint64_t(1)));
          s.value = index;
        },
        [&](slot_type& s) { index = atomic_load(s.value); });
  }
  DISC_HD bool erase_uncounted(const K& key) const {
    slot_type* s = locate(key);
    if (!s) return false;
    K expected = key;
    return detail::bit_equal(atomic_cas(s->key, expected, sentinels_.erased_key), key);
  }

  /// True when slot `i` holds a key (not empty, erased or being written).
  DISC_HD bool is_live(std::size_t i) const {
    return !sentinels_.is_reserved(slots_[i].key);
  }
  DISC_HD const slot_type& slot(std::size_t i) const {
    return slots_[i];
  }

 private:
  DISC_HD insert_status counted(insert_status st) const {
    if (st == insert_status::inserted) atomic_fetch_add(counters_[0], std::uint64_t(1));
    return st;
  }

  /// The key of slot `s` for probing. On the device a plain load, which L1 may serve stale: that is
  /// safe because a slot only ever moves from empty to locked to its key (erase runs in calls of
  /// its own), so a stale empty is corrected by the CAS that follows, a stale locked by the
  /// atomic wait, and any other key is final. The host reads atomically (a plain move on x86).
  DISC_HD K peek_key(const slot_type& s) const {
#if defined(__CUDA_ARCH__)
    return s.key;
#else
    return atomic_load(const_cast<K&>(s.key));
#endif
  }

  DISC_HD bool locate_unsynchronized(const K& key) const {
    if (capacity_ == 0) return false;
    probe_sequence p = Probing::start(hash_(key), capacity_ - 1);
    for (std::size_t i = 0; i < capacity_; ++i, p.advance()) {
      const K k = slots_[p.position].key;
      if (detail::bit_equal(k, key)) return true;
      if (detail::bit_equal(k, sentinels_.empty_key)) return false;
    }
    return false;
  }

  /// Waits out a concurrent writer of slot `s` and returns its settled key.
  DISC_HD K settled_key(slot_type& s) const {
    K k = atomic_load(s.key);
    while (detail::bit_equal(k, sentinels_.locked_key))
      k = atomic_load(s.key);
    return k;
  }

  DISC_HD slot_type* locate(const K& key) const {
    if (capacity_ == 0) return nullptr;
    probe_sequence p = Probing::start(hash_(key), capacity_ - 1);
    for (std::size_t i = 0; i < capacity_; ++i, p.advance()) {
      slot_type& s = slots_[p.position];
      K k = settled_key(s);
      if (detail::bit_equal(k, key)) {
        disc::atomic_thread_fence(
            memory_order_acquire);  // pairs with the writer's release of the key
        return &s;
      }
      if (detail::bit_equal(k, sentinels_.empty_key)) return nullptr;
    }
    return nullptr;
  }

  // A new key is claimed by swapping empty -> locked, its value written, and the key published
  // with a release store; so whoever sees the key also sees its value, and racing inserts of
  // one key agree on a single slot. Tombstones are never reused here (that could duplicate a key
  // that sits further down the chain); rehash drops them.
  template <class OnClaim, class OnPresent>
  DISC_HD insert_status probe_insert(const K& key, OnClaim&& on_claim,
                                     OnPresent&& on_present) const {
    if (capacity_ == 0) return insert_status::full;
    probe_sequence p = Probing::start(hash_(key), capacity_ - 1);
    for (std::size_t i = 0; i < capacity_; ++i, p.advance()) {
      slot_type& s = slots_[p.position];
      K k = peek_key(s);
      if (detail::bit_equal(k, key) || detail::bit_equal(k, sentinels_.locked_key)) {
        k = settled_key(s);
      }
      if (detail::bit_equal(k, sentinels_.empty_key)) {
        k = atomic_cas(s.key, sentinels_.empty_key, sentinels_.locked_key);
        if (detail::bit_equal(k, sentinels_.empty_key)) {
          on_claim(s);
          atomic_store(s.key, key, memory_order_release);
          return insert_status::inserted;
        }
        k = settled_key(s);  // lost the race for this slot: see who won
      }
      if (detail::bit_equal(k, key)) {
        disc::atomic_thread_fence(memory_order_acquire);
        on_present(s);
        return insert_status::present;
      }
    }
    return insert_status::full;
  }

  template <class Op>
  DISC_HD static void apply_atomic(V& target, const V& value, Op op) {
    if constexpr (std::is_arithmetic_v<V> && std::is_same_v<Op, plus>) {
      atomic_fetch_add(target, value);
    } else if constexpr (std::is_arithmetic_v<V> && std::is_same_v<Op, minimum>) {
      atomic_fetch_min(target, value);
    } else if constexpr (std::is_arithmetic_v<V> && std::is_same_v<Op, maximum>) {
      atomic_fetch_max(target, value);
    } else {
      using B = detail::bits_t<V>;
      B& raw = reinterpret_cast<B&>(target);
      B old = atomic_load(raw);
      while (true) {
        B next = detail::to_bits(static_cast<V>(op(detail::from_bits<V>(old), value)));
        B seen = atomic_cas(raw, old, next);
        if (seen == old) return;
        old = seen;
      }
    }
  }

  slot_type* slots_ = nullptr;
  std::size_t capacity_ = 0;
  hash_map_sentinels<K, V> sentinels_{};
  std::uint64_t* counters_ = nullptr;  // [0] size, [1] tombstones, [2] next dense index
  Hash hash_{};
};

}  // namespace disc

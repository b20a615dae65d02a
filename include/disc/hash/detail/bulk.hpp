// The parallel loops behind hash_map's bulk calls. They are free functions because nvcc accepts
// extended (__host__ __device__) lambdas only inside functions that are not private members.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/functional.hpp>
#include <disc/core/numeric.hpp>
#include <disc/hash/hash_map_ref.hpp>

#include <cstddef>
#include <cstdint>

namespace disc::detail {

/// How many keys ahead the bulk loops prefetch home slots on the host (a few cache-miss
/// latencies' worth of probes).
inline constexpr std::size_t prefetch_distance = 16;

/// i when keys[i] equals a reserved sentinel, else ~0: the terms of first_reserved_key.
template <class K, class V>
struct reserved_key_index {
  view<const K> keys;
  hash_map_sentinels<K, V> s;
  DISC_HD std::size_t operator()(std::size_t i) const {
    return s.is_reserved(keys[i]) ? i : ~std::size_t(0);
  }
};

/// The index of the first key equal to a reserved sentinel, or ~0 when there is none.
template <class P, class K, class V>
std::size_t first_reserved_key(const P& policy, view<const K> keys, hash_map_sentinels<K, V> s) {
  return transform_reduce(policy, keys.size(), reserved_key_index<K, V>{keys, s}, ~std::size_t(0),
                          minimum{});
}

/// flags[i] = whether f(i) returned true: the loop body of count_true.
template <class F>
struct store_flag {
  view<std::uint8_t> flags;
  F f;
  DISC_HD void operator()(std::size_t i) const { flags[i] = f(i) ? 1 : 0; }
};

/// Runs f(i) for i in [0, n), each as its own loop iteration (one GPU thread each, for the most
/// requests in flight), and returns how many returned true. Each result leaves a flag and the
/// count is a reduction of the flags: no thread contends on a shared counter, and no reduction
/// has to evaluate a side-effecting functor exactly once.
template <class P, class F>
std::size_t count_true(const P& policy, std::size_t n, F f) {
  buffer<std::uint8_t, memory_space_t<P>> done(policy, n);
  for_each_index(policy, n, store_flag<F>{done.view(), f});
  return reduce(policy, done, std::size_t{0});
}

/// Whether op(r, i) inserted key i as new, after prefetching the home slot of the key
/// prefetch_distance ahead: the per-key test of count_inserted.
template <class Ref, class K, class Op>
struct is_inserted_key {
  Ref r;
  view<const K> keys;
  std::size_t n;
  Op op;
  DISC_HD bool operator()(std::size_t i) const {
    if (i + prefetch_distance < n) r.prefetch(keys[i + prefetch_distance]);
    return op(r, i) == insert_status::inserted;
  }
};

/// Runs op(ref, i) for every key and returns how many keys were new; the host prefetches the
/// home slots a few keys ahead.
template <class P, class Ref, class K, class Op>
std::size_t count_inserted(const P& policy, Ref r, view<const K> keys, Op op) {
  const std::size_t n = keys.size();
  return count_true(policy, n, is_inserted_key<Ref, K, Op>{r, keys, n, op});
}

/// Inserts the entry of slot i of `from` into `to` when the slot is live.
template <class Ref>
struct reinsert_live_slot {
  Ref from, to;
  DISC_HD void operator()(std::size_t i) const {
    if (from.is_live(i)) to.insert_uncounted(from.slot(i).key, from.slot(i).value);
  }
};

/// Inserts every live entry of `from` into `to` (distinct keys, so no merging is needed).
template <class P, class Ref>
void reinsert_all(const P& policy, Ref from, Ref to) {
  for_each_index(policy, from.capacity(), reinsert_live_slot<Ref>{from, to});
}

/// c[0] += size_delta, c[1] += tombstone_delta (run once, by one thread).
struct add_counter_deltas {
  view<std::uint64_t> c;
  std::int64_t size_delta, tombstone_delta;
  DISC_HD void operator()(std::size_t) const {
    c[0] += static_cast<std::uint64_t>(size_delta);
    c[1] += static_cast<std::uint64_t>(tombstone_delta);
  }
};

/// counters[0] += size_delta, counters[1] += tombstone_delta, on the policy's side.
template <class P>
void add_to_counters(const P& policy, view<std::uint64_t> c, std::int64_t size_delta,
                     std::int64_t tombstone_delta) {
  for_each_index(policy, 1, add_counter_deltas{c, size_delta, tombstone_delta});
}

/// Whether slot i holds a live entry.
template <class Ref>
struct is_live_slot {
  Ref r;
  DISC_HD bool operator()(std::uint64_t i) const { return r.is_live(i); }
};

/// Writes the slot indices of live entries to `where` (ascending) and returns how many.
template <class P, class Ref>
std::size_t live_slots(const P& policy, Ref r, view<std::uint64_t> where) {
  return select_indices(policy, r.capacity(), where, is_live_slot<Ref>{r});
}

/// keys[i], values[i] = the entry in slot where[i].
template <class Ref, class K, class V>
struct write_slot_entry {
  Ref r;
  view<const std::uint64_t> where;
  view<K> keys;
  view<V> values;
  DISC_HD void operator()(std::size_t i) const {
    keys[i] = r.slot(where[i]).key;
    values[i] = r.slot(where[i]).value;
  }
};

/// keys[i], values[i] = the entry in slot where[i].
template <class P, class Ref, class K, class V>
void gather_entries(const P& policy, Ref r, view<const std::uint64_t> where, view<K> keys,
                    view<V> values) {
  for_each_index(policy, keys.size(), write_slot_entry<Ref, K, V>{r, where, keys, values});
}

}  // namespace disc::detail

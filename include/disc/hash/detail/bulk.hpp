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

/// The index of the first key equal to a reserved sentinel, or ~0 when there is none.
template <class P, class K, class V>
std::size_t first_reserved_key(const P& policy, view<const K> keys, hash_map_sentinels<K, V> s) {
  return transform_reduce(
      policy, keys.size(),
      [=] DISC_HD(std::size_t i) { return s.is_reserved(keys[i]) ? i : ~std::size_t(0); },
      ~std::size_t(0), minimum{});
}

/// Runs f(i) for i in [0, n), each as its own loop iteration (one GPU thread each, for the most
/// requests in flight), and returns how many returned true. Each result leaves a flag and the
/// count is a reduction of the flags: no thread contends on a shared counter, and no reduction
/// has to evaluate a side-effecting functor exactly once.
template <class P, class F>
std::size_t count_true(const P& policy, std::size_t n, F f) {
  buffer<std::uint8_t, memory_space_t<P>> done(policy, n);
  auto flags = done.view();
  for_each_index(policy, n, [=] DISC_HD(std::size_t i) { flags[i] = f(i) ? 1 : 0; });
  return reduce(policy, done, std::size_t{0});
}

/// Runs op(ref, i) for every key and returns how many keys were new; the host prefetches the
/// home slots a few keys ahead.
template <class P, class Ref, class K, class Op>
std::size_t count_inserted(const P& policy, Ref r, view<const K> keys, Op op) {
  const std::size_t n = keys.size();
  return count_true(policy, n, [=] DISC_HD(std::size_t i) {
    if (i + prefetch_distance < n) r.prefetch(keys[i + prefetch_distance]);
    return op(r, i) == insert_status::inserted;
  });
}

/// Inserts every live entry of `from` into `to` (distinct keys, so no merging is needed).
template <class P, class Ref>
void reinsert_all(const P& policy, Ref from, Ref to) {
  for_each_index(policy, from.capacity(), [=] DISC_HD(std::size_t i) {
    if (from.is_live(i)) to.insert_uncounted(from.slot(i).key, from.slot(i).value);
  });
}

/// counters[0] += size_delta, counters[1] += tombstone_delta, on the policy's side.
template <class P>
void add_to_counters(const P& policy, view<std::uint64_t> c, std::int64_t size_delta,
                     std::int64_t tombstone_delta) {
  for_each_index(policy, 1, [=] DISC_HD(std::size_t) {
    c[0] += static_cast<std::uint64_t>(size_delta);
    c[1] += static_cast<std::uint64_t>(tombstone_delta);
  });
}

/// Writes the slot indices of live entries to `where` (ascending) and returns how many.
template <class P, class Ref>
std::size_t live_slots(const P& policy, Ref r, view<std::uint64_t> where) {
  return select_indices(policy, r.capacity(), where,
                        [=] DISC_HD(std::uint64_t i) { return r.is_live(i); });
}

/// keys[i], values[i] = the entry in slot where[i].
template <class P, class Ref, class K, class V>
void gather_entries(const P& policy, Ref r, view<const std::uint64_t> where, view<K> keys,
                    view<V> values) {
  for_each_index(policy, keys.size(), [=] DISC_HD(std::size_t i) {
    keys[i] = r.slot(where[i]).key;
    values[i] = r.slot(where[i]).value;
  });
}

}  // namespace disc::detail

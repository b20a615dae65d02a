// disc::hash_map: an open-addressing hash map with bulk operations on both backends.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/copy.hpp>
#include <disc/core/detail/accessible.hpp>
#include <disc/core/numeric.hpp>
#include <disc/hash/detail/bulk.hpp>
#include <disc/hash/hash_map_ref.hpp>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <string>

namespace disc {

/// Construction options of a hash_map.
template <hash_key K, hash_value V>
struct hash_map_options {
  /// Bulk inserts grow the table first whenever the batch could push
  /// (size + tombstones + batch) / capacity above this; must lie in (0, 1).
  double max_load_factor = 0.8;
  hash_map_sentinels<K, V> sentinels{};
};

namespace detail {
/// Inserts (keys[i], values[i]) through the ref: the per-key op of hash_map::insert.
template <class Ref, class Keys, class Values>
struct insert_entry {
  Keys keys;
  Values values;
  DISC_HD insert_status operator()(Ref r, std::size_t i) const {
    return r.insert_uncounted(keys[i], values[i]);
  }
};

/// Inserts (keys[i], values[i]) or folds values[i] in with op: hash_map::insert_or_apply's op.
template <class Ref, class Keys, class Values, class Op>
struct insert_or_apply_entry {
  Keys keys;
  Values values;
  Op op;
  DISC_HD insert_status operator()(Ref r, std::size_t i) const {
    return r.insert_or_apply_uncounted(keys[i], values[i], op);
  }
};

/// Inserts keys[i] in index mode and writes its dense index to indices[i] (unless indices is
/// empty): hash_map::insert_index's op.
template <class Ref, class V, class Keys, class Indices>
struct insert_index_entry {
  Keys keys;
  Indices indices;
  DISC_HD insert_status operator()(Ref r, std::size_t i) const {
    V index{};
    insert_status st = r.insert_index_uncounted(keys[i], index);
    if (!indices.empty()) indices[i] = index;
    return st;
  }
};

/// values[i] = the value of keys[i], prefetching the home slot of a key a few ahead.
template <class Ref, class Keys, class Values>
struct find_value {
  Ref r;
  Keys keys;
  Values values;
  DISC_HD void operator()(std::size_t i) const {
    if (i + prefetch_distance < keys.size()) r.prefetch(keys[i + prefetch_distance]);
    values[i] = r.find_unsynchronized(keys[i]);
  }
};

/// out[i] = 1 when keys[i] is present, else 0.
template <class Ref, class Keys, class Out>
struct contains_flag {
  Ref r;
  Keys keys;
  Out out;
  DISC_HD void operator()(std::size_t i) const {
    out[i] = r.contains_unsynchronized(keys[i]) ? 1 : 0;
  }
};

/// Erases keys[i]; whether it was present.
template <class Ref, class Keys>
struct erase_key {
  Ref r;
  Keys keys;
  DISC_HD bool operator()(std::size_t i) const { return r.erase_uncounted(keys[i]); }
};

/// f(key, value) of slot i when the slot is live: the loop body of hash_map::for_each.
template <class Ref, class F>
struct call_on_live_slot {
  Ref r;
  F f;
  DISC_HD void operator()(std::size_t i) const {
    if (r.is_live(i)) f(r.slot(i).key, r.slot(i).value);
  }
};
}  // namespace detail

/// An open-addressing hash map from 4/8-byte keys to 4/8-byte values, in memory space `Memory`,
/// with bulk operations that take the execution policy first. Capacities are powers of two.
///
/// Semantics:
/// - `insert` keeps the value of a key that is already present; within one batch a duplicated
///   key ends with one of its values (unspecified which).
/// - `insert_or_apply` reduces values into the table with an associative, commutative op
///   (disc::plus / minimum / maximum use native atomics, other functors a compare-and-swap loop).
/// - `insert_index` (index mode) gives every new key the next dense index 0, 1, 2, ... and returns
///   each key's index; indices survive growth and rehash (never reused after erase), so callers
///   keep large payloads in arrays indexed by them. Which new key gets which index is unspecified.
/// - `erase` leaves tombstones; `rehash` (and any growth) drops them.
/// - Keys equal to a reserved sentinel are rejected with disc::error before anything changes.
/// Bulk inserts never fail for lack of room: they grow first. A call that throws leaves the map
/// as it was. Slot order (retrieve_all, for_each) is unspecified.
template <hash_key K, hash_value V, memory_space Memory, class Hash = murmur_hash,
          class Probing = linear_probing>
class hash_map {
 public:
  using key_type = K;
  using mapped_type = V;
  using memory_space = Memory;
  using ref_type = hash_map_ref<K, V, Hash, Probing>;
  using slot_type = typename ref_type::slot_type;

  /// An empty map with room for `capacity` keys below the maximum load factor.
  /// Throws disc::error for a max_load_factor outside (0, 1) or sentinels that coincide.
  template <policy_for<Memory> P>
  explicit hash_map(const P& policy, std::size_t capacity = 0, hash_map_options<K, V> options = {})
      : options_(options), counters_(policy, 3) {
    const auto& s = options.sentinels;
    require(options.max_load_factor > 0 && options.max_load_factor < 1, "disc::hash_map",
            "max_load_factor must lie in (0, 1)");
    require(!detail::bit_equal(s.empty_key, s.erased_key)
                && !detail::bit_equal(s.empty_key, s.locked_key)
                && !detail::bit_equal(s.erased_key, s.locked_key),
            "disc::hash_map", "the empty, erased and locked key sentinels must differ");
    fill(policy, counters_, std::uint64_t{0});
    reserve(policy, capacity);
  }

  /// Number of keys. Waits for the policy's stream.
  template <policy_for<Memory> P>
  [[nodiscard]] std::size_t size(const P& policy) const {
    return read_counters(policy)[0];
  }
  [[nodiscard]] std::size_t capacity() const noexcept { return slots_.size(); }
  [[nodiscard]] double max_load_factor() const noexcept { return options_.max_load_factor; }
  [[nodiscard]] const hash_map_sentinels<K, V>& sentinels() const noexcept {
    return options_.sentinels;
  }

  /// The kernel-side view (see hash_map_ref); invalidated by calls that may grow or rehash.
  [[nodiscard]] ref_type ref() const noexcept {
    return ref_type(const_cast<slot_type*>(slots_.data()), slots_.size(), options_.sentinels,
                    const_cast<std::uint64_t*>(counters_.data()));
  }

  /// Grows so that `n` keys in total fit below the maximum load factor.
  template <policy_for<Memory> P>
  void reserve(const P& policy, std::size_t n) {
    const std::size_t needed = capacity_for(n);
    if (needed > capacity()) rehash(policy, needed);
  }

  /// Rebuilds the table with `new_capacity` slots (rounded up to a power of two, at least what the
  /// current keys need), dropping tombstones. Throws disc::error (map unchanged) if memory fails.
  template <policy_for<Memory> P>
  void rehash(const P& policy, std::size_t new_capacity = 0) {
    auto counts = read_counters(policy);
    new_capacity = std::bit_ceil(std::max({new_capacity, capacity_for(counts[0]), std::size_t{1}}));
    buffer<slot_type, Memory> next(policy, new_capacity);
    fill(policy, next, slot_type{options_.sentinels.empty_key, options_.sentinels.empty_value});
    detail::reinsert_all(policy, ref(),
                         ref_type(next.data(), next.size(), options_.sentinels, counters_.data()));
    slots_ = std::move(next);
    set_counter(policy, 1, 0);
  }

  /// Removes every key; keeps the capacity and restarts dense indices at 0.
  template <policy_for<Memory> P>
  void clear(const P& policy) {
    fill(policy, slots_, slot_type{options_.sentinels.empty_key, options_.sentinels.empty_value});
    fill(policy, counters_, std::uint64_t{0});
  }

  /// Inserts (keys[i], values[i]); returns how many keys were new.
  template <policy_for<Memory> P, viewable Keys, viewable Values>
  std::size_t insert(const P& policy, Keys&& keys_arg, Values&& values_arg) {
    auto keys = as_view(keys_arg);
    auto values = as_view(values_arg);
    detail::require_equal_sizes(keys.size(), values.size(), "disc::hash_map::insert", "keys",
                                "values");
    detail::require_accessible(policy, values, "disc::hash_map::insert", "values");
    return bulk_insert(
        policy, keys, "disc::hash_map::insert",
        detail::insert_entry<ref_type, decltype(keys), decltype(values)>{keys, values});
  }

  /// Inserts (keys[i], values[i]) or folds values[i] into the present value with `op`.
  template <policy_for<Memory> P, viewable Keys, viewable Values, class Op>
  std::size_t insert_or_apply(const P& policy, Keys&& keys_arg, Values&& values_arg, Op op) {
    auto keys = as_view(keys_arg);
    auto values = as_view(values_arg);
    detail::require_equal_sizes(keys.size(), values.size(), "disc::hash_map::insert_or_apply",
                                "keys", "values");
    detail::require_accessible(policy, values, "disc::hash_map::insert_or_apply", "values");
    return bulk_insert(
        policy, keys, "disc::hash_map::insert_or_apply",
        detail::insert_or_apply_entry<ref_type, decltype(keys), decltype(values), Op>{keys, values,
                                                                                      op});
  }

  /// Index mode: indices[i] = the dense index of keys[i] (new keys take the next ones); returns how
  /// many keys were new. `indices` may be empty when only the insertion is wanted.
  template <policy_for<Memory> P, viewable Keys, viewable Indices>
  std::size_t insert_index(const P& policy, Keys&& keys_arg, Indices&& indices_arg) {
    auto keys = as_view(keys_arg);
    auto indices = as_view(indices_arg);
    if (!indices.empty()) {
      detail::require_equal_sizes(keys.size(), indices.size(), "disc::hash_map::insert_index",
                                  "keys", "indices");
      detail::require_accessible(policy, indices, "disc::hash_map::insert_index", "indices");
    }
    return bulk_insert(
        policy, keys, "disc::hash_map::insert_index",
        detail::insert_index_entry<ref_type, V, decltype(keys), decltype(indices)>{keys, indices});
  }

  /// The number of dense indices handed out so far (index mode).
  template <policy_for<Memory> P>
  [[nodiscard]] std::size_t index_count(const P& policy) const {
    return read_counters(policy)[2];
  }

  /// values[i] = the value of keys[i], or sentinels().empty_value when absent.
  template <policy_for<Memory> P, viewable Keys, viewable Values>
  void find(const P& policy, Keys&& keys_arg, Values&& values_arg) {
    auto keys = as_view(keys_arg);
    auto values = as_view(values_arg);
    detail::require_equal_sizes(keys.size(), values.size(), "disc::hash_map::find", "keys",
                                "values");
    detail::require_accessible(policy, keys, "disc::hash_map::find", "keys");
    detail::require_accessible(policy, values, "disc::hash_map::find", "values");
    for_each_index(
        policy, keys.size(),
        detail::find_value<ref_type, decltype(keys), decltype(values)>{ref(), keys, values});
  }

  /// out[i] = 1 when keys[i] is present, else 0.
  template <policy_for<Memory> P, viewable Keys, viewable Out>
  void contains(const P& policy, Keys&& keys_arg, Out&& out_arg) {
    auto keys = as_view(keys_arg);
    auto out = as_view(out_arg);
    detail::require_equal_sizes(keys.size(), out.size(), "disc::hash_map::contains", "keys", "out");
    detail::require_accessible(policy, keys, "disc::hash_map::contains", "keys");
    detail::require_accessible(policy, out, "disc::hash_map::contains", "out");
    for_each_index(
        policy, keys.size(),
        detail::contains_flag<ref_type, decltype(keys), decltype(out)>{ref(), keys, out});
  }

  /// Erases the keys (absent ones are ignored); returns how many were erased.
  template <policy_for<Memory> P, viewable Keys>
  std::size_t erase(const P& policy, Keys&& keys_arg) {
    auto keys = as_view(keys_arg);
    detail::require_accessible(policy, keys, "disc::hash_map::erase", "keys");
    std::size_t erased = detail::count_true(
        policy, keys.size(), detail::erase_key<ref_type, decltype(keys)>{ref(), keys});
    detail::add_to_counters(policy, counters_.view(), -static_cast<std::int64_t>(erased),
                            static_cast<std::int64_t>(erased));
    return erased;
  }

  /// Calls f(key, value) for every entry, in parallel and in no particular order.
  template <policy_for<Memory> P, class F>
  void for_each(const P& policy, F f) {
    for_each_index(policy, capacity(), detail::call_on_live_slot<ref_type, F>{ref(), f});
  }

  /// All entries, compacted, in unspecified order.
  template <policy_for<Memory> P>
  std::pair<buffer<K, Memory>, buffer<V, Memory>> retrieve_all(const P& policy) {
    buffer<std::uint64_t, Memory> where(policy, capacity());
    std::size_t n = detail::live_slots(policy, ref(), where.view());
    buffer<K, Memory> keys(policy, n);
    buffer<V, Memory> values(policy, n);
    detail::gather_entries(policy, ref(), view<const std::uint64_t>(where.view()), keys.view(),
                           values.view());
    return {std::move(keys), std::move(values)};
  }

 private:
  std::size_t capacity_for(std::size_t n) const {
    return n == 0 ? 0
                  : static_cast<std::size_t>(
                        std::ceil(static_cast<double>(n) / options_.max_load_factor))
                        + 1;
  }

  template <class P>
  std::array<std::uint64_t, 3> read_counters(const P& policy) const {
    auto host = to_host(policy, counters_);
    return {host[0], host[1], host[2]};
  }
  template <class P>
  void set_counter(const P& policy, int which, std::uint64_t value) {
    fill(policy, counters_.view().subview(which, 1), value);
  }
  /// Rejects reserved keys (reporting the first), grows if the batch could overflow the load
  /// limit, then runs `op(ref, i)` for every key and counts the inserted ones.
  template <class P, class Op>
  std::size_t bulk_insert(const P& policy, view<const K> keys, const char* where, Op op) {
    if (keys.empty()) return 0;
    detail::require_accessible(policy, keys, where, "keys");
    std::size_t first_bad = detail::first_reserved_key(policy, keys, options_.sentinels);
    if (first_bad != ~std::size_t(0)) {
      throw error(where, "key " + std::to_string(first_bad)
                             + " equals a reserved sentinel (empty, erased or locked key)");
    }
    auto counts = read_counters(policy);
    if (static_cast<double>(counts[0] + counts[1] + keys.size())
        > options_.max_load_factor * static_cast<double>(capacity())) {
      rehash(policy, capacity_for(counts[0] + keys.size()));
    }
    std::size_t inserted = detail::count_inserted(policy, ref(), keys, op);
    detail::add_to_counters(policy, counters_.view(), static_cast<std::int64_t>(inserted), 0);
    return inserted;
  }

  hash_map_options<K, V> options_;
  buffer<slot_type, Memory> slots_;
  buffer<std::uint64_t, Memory> counters_;
};

}  // namespace disc

// hash_map bulk insert, find (hits and misses) and insert_or_apply, 64-bit keys, 32-bit values,
// at fixed loads of an L2-resident (2^21 slots) and a DRAM-sized (2^26 slots) table, plus
// std::unordered_map as the host reference.
#include "support/harness.hpp"

#include <disc/hash.hpp>

#include <algorithm>
#include <random>
#include <unordered_map>
#include <vector>

namespace hash_map_bench {

using key_t = std::uint64_t;
using value_t = std::uint32_t;

/// Distinct random keys (below the reserved sentinels); the second half is disjoint from the first.
std::vector<key_t> distinct_keys(std::size_t n, std::uint64_t seed) {
  std::vector<key_t> keys(n);
  std::mt19937_64 rng(seed);
  for (std::size_t i = 0; i < n; ++i)
    keys[i] = (rng() & ~std::uint64_t(0xFFFFF)) | i;  // unique
  return keys;
}

struct table_case {
  std::size_t slots;
  std::size_t keys;
};
table_case parse(const benchmark::State& state) {
  std::size_t slots = std::size_t{1} << state.range(0);
  return {slots, static_cast<std::size_t>(slots * (state.range(1) / 100.0))};
}

template <class P>
auto make_table(const P& policy, std::size_t slots) {
  disc::hash_map_options<key_t, value_t> options;
  options.max_load_factor = 0.95;  // the load is set by the key count, not by growth
  disc::hash_map<key_t, value_t, disc::memory_space_t<P>> map(policy, 0, options);
  map.rehash(policy, slots);
  return map;
}

template <class P>
void hash_insert(benchmark::State& state, const P& policy) {
  auto [slots, n] = parse(state);
  auto keys = disc::to_buffer(policy, distinct_keys(n, 1));
  auto values = disc::to_buffer(policy, std::vector<value_t>(n, 7));
  auto map = make_table(policy, slots);
  disc_bench::timed_loop(
      state, policy, [&] { map.clear(policy); }, [&] { map.insert(policy, keys, values); });
  state.counters["load"] = static_cast<double>(n) / static_cast<double>(map.capacity());
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
}

template <class P>
void hash_insert_or_apply(benchmark::State& state, const P& policy) {
  auto [slots, n] = parse(state);
  auto keys = disc::to_buffer(policy, distinct_keys(n, 1));
  auto values = disc::to_buffer(policy, std::vector<value_t>(n, 1));
  auto map = make_table(policy, slots);
  disc_bench::timed_loop(
      state, policy, [&] { map.clear(policy); },
      [&] { map.insert_or_apply(policy, keys, values, disc::plus{}); });
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
}

template <class P>
void find_benchmark(benchmark::State& state, const P& policy, bool hits) {
  auto [slots, n] = parse(state);
  auto all = distinct_keys(2 * n, 1);
  auto keys = disc::to_buffer(policy, disc::view<const key_t>(all.data(), n));
  auto queries = disc::to_buffer(policy, disc::view<const key_t>(all.data() + (hits ? 0 : n), n));
  auto values = disc::to_buffer(policy, std::vector<value_t>(n, 7));
  disc::buffer<value_t, disc::memory_space_t<P>> out(policy, n);
  auto map = make_table(policy, slots);
  map.insert(policy, keys, values);
  disc_bench::timed_loop(
      state, policy, [] {}, [&] { map.find(policy, queries, out); });
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
}
template <class P>
void hash_find_hits(benchmark::State& state, const P& policy) {
  find_benchmark(state, policy, true);
}
template <class P>
void hash_find_misses(benchmark::State& state, const P& policy) {
  find_benchmark(state, policy, false);
}

/// 2^21 slots on every backend; 2^26 slots only where the table is on the GPU (the 2-core host
/// would take minutes per case).
auto loads = [](benchmark::internal::Benchmark* b, const auto& policy) {
  constexpr bool on_gpu = disc::is_cuda_policy_v<std::remove_cvref_t<decltype(policy)>>;
  for (int load : {50, 80, 90})
    b->Args({21, load});
  if (on_gpu)
    for (int load : {50, 80, 90})
      b->Args({26, load});
  b->Iterations(on_gpu ? 20 : 3);
};

DISC_BENCH_BACKENDS(hash_insert, loads);
DISC_BENCH_BACKENDS(hash_find_hits, loads);
DISC_BENCH_BACKENDS(hash_find_misses, loads);
DISC_BENCH_BACKENDS(hash_insert_or_apply, loads);

/// The host reference: std::unordered_map, reserved, single-threaded insert and find.
void std_unordered_map_insert_find(benchmark::State& state) {
  auto [slots, n] = parse(state);
  auto keys = distinct_keys(n, 1);
  // Queries in an order unrelated to insertion, as disc's find benchmarks issue them; in insertion
  // order the list nodes would be visited in allocation order and flatter the reference.
  auto queries = keys;
  std::shuffle(queries.begin(), queries.end(), std::mt19937_64(2));
  double insert_s = 0, find_s = 0;
  for (auto _ : state) {
    std::unordered_map<key_t, value_t> map;
    map.reserve(n);
    auto t0 = std::chrono::steady_clock::now();
    for (auto k : keys)
      map.emplace(k, 7);
    auto t1 = std::chrono::steady_clock::now();
    std::size_t found = 0;
    for (auto k : keys)
      found += map.find(k)->second;
    auto t2 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(found);
    insert_s += std::chrono::duration<double>(t1 - t0).count();
    find_s += std::chrono::duration<double>(t2 - t1).count();
    state.SetIterationTime(std::chrono::duration<double>(t2 - t0).count());
  }
  state.counters["insert_per_s"] = static_cast<double>(n * state.iterations()) / insert_s;
  state.counters["find_per_s"] = static_cast<double>(n * state.iterations()) / find_s;
}
BENCHMARK(std_unordered_map_insert_find)
    ->Args({21, 80})
    ->Iterations(3)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace hash_map_bench

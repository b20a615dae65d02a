// sort_by_key and reduce_by_key of 64-bit keys with 32-bit values on both backends.
#include "support/harness.hpp"

#include <random>
#include <vector>

namespace core_sort_reduce_bench {

std::vector<std::uint64_t> random_keys(std::size_t n, std::uint64_t distinct) {
  std::mt19937_64 rng(12345);
  std::uniform_int_distribution<std::uint64_t> dist(0, distinct - 1);
  std::vector<std::uint64_t> keys(n);
  for (auto& k : keys)
    k = dist(rng) * 0x9E3779B97F4A7C15ull;  // spread over all 64 bits
  return keys;
}

template <class P>
void sort_by_key_u64(benchmark::State& state, const P& policy) {
  const auto n = static_cast<std::size_t>(state.range(0));
  auto host_keys = random_keys(n, n);
  auto source = disc::to_buffer(policy, host_keys);
  using M = disc::memory_space_t<P>;
  disc::buffer<std::uint64_t, M> keys(policy, n);
  disc::buffer<std::uint32_t, M> values(policy, n);
  disc_bench::timed_loop(
      state, policy,
      [&] {
        disc::copy(policy, source, keys);
        disc::sequence(policy, values);
      },
      [&] { disc::sort_by_key(policy, keys, values); });
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
}

template <class P>
void reduce_by_key_u64(benchmark::State& state, const P& policy) {
  const auto n = static_cast<std::size_t>(state.range(0));
  // Sorted keys with runs of 8 on average: the shape voxel and instance counting produce.
  auto host_keys = random_keys(n, n / 8 + 1);
  std::sort(host_keys.begin(), host_keys.end());
  auto keys = disc::to_buffer(policy, host_keys);
  using M = disc::memory_space_t<P>;
  disc::buffer<std::uint32_t, M> values(policy, n), values_out(policy, n);
  disc::buffer<std::uint64_t, M> keys_out(policy, n);
  disc::fill(policy, values, std::uint32_t{1});
  std::size_t runs = 0;
  disc_bench::timed_loop(
      state, policy, [] {},
      [&] { runs = disc::reduce_by_key(policy, keys, values, keys_out, values_out); });
  state.counters["runs"] = static_cast<double>(runs);
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
}

auto sizes = [](benchmark::internal::Benchmark* b) {
  b->Arg(1'000'000)->Arg(100'000'000)->Iterations(5);
};

DISC_BENCH_BACKENDS(sort_by_key_u64, sizes);
DISC_BENCH_BACKENDS(reduce_by_key_u64, sizes);

}  // namespace core_sort_reduce_bench

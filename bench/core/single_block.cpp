// Short scans and selections on CUDA: disc's one-block path (core/detail/single_block.hpp, one
// launch) against the device-wide calls it replaces for inputs of at most 16384 elements (a
// Thrust scan: CUB's tile-state initialisation and sweep behind Thrust's dispatch; a CUB
// selection with its count in device memory). 100 calls back to back are timed with events from
// before the first enqueue to after the last completes, so a call's CPU cost counts where it
// exceeds its GPU time, as it does in a mapping frame.
#include "support/harness.hpp"

#if DISC_HAS_CUDA
#include <thrust/iterator/counting_iterator.h>
#include <thrust/scan.h>

#include <cub/device/device_select.cuh>

namespace core_single_block_bench {

constexpr int calls = 100;

struct is_even_at {
  disc::view<const std::uint32_t> v;
  DISC_HD bool operator()(std::uint32_t i) const { return (v[i] & 1u) == 0; }
};

template <class Call>
void time_calls(benchmark::State& state, const disc::cuda& policy, Call call) {
  disc_bench::timed_loop(
      state, policy, [] {},
      [&] {
        for (int k = 0; k < calls; ++k)
          call();
      });
  state.SetItemsProcessed(state.iterations() * calls);
}

void scan_one_block(benchmark::State& state) {
  const disc::cuda policy;
  disc::buffer<std::uint32_t, disc::device_memory> v(policy, std::size_t(state.range(0)));
  disc::fill(policy, v, 1u);
  time_calls(state, policy, [&] { disc::inclusive_scan(policy, v, v, disc::maximum{}); });
}

void scan_device_wide(benchmark::State& state) {
  const disc::cuda policy;
  disc::buffer<std::uint32_t, disc::device_memory> v(policy, std::size_t(state.range(0)));
  disc::fill(policy, v, 1u);
  time_calls(state, policy, [&] {
    disc::detail::with_thrust(policy, "bench", [&](auto&& tp) {
      thrust::inclusive_scan(tp, v.data(), v.data() + v.size(), v.data(), disc::maximum{});
    });
  });
}

/// The selections' input: v = 0..n-1, every even value kept.
struct select_case {
  disc::cuda policy;
  std::size_t n;
  disc::buffer<std::uint32_t, disc::device_memory> v, out;
  disc::buffer<std::int64_t, disc::device_memory> count;
  explicit select_case(std::size_t size)
      : n(size), v(policy, size), out(policy, size), count(policy, 1) {
    disc::sequence(policy, v, 0u);
  }
};

void select_one_block(benchmark::State& state) {
  select_case c(std::size_t(state.range(0)));
  time_calls(state, c.policy, [&] {
    disc::detail::select_indices_into(c.policy, c.n, c.out, is_even_at{c.v.view()}, c.count.view());
  });
}

void select_device_wide(benchmark::State& state) {
  select_case c(std::size_t(state.range(0)));
  time_calls(state, c.policy, [&] {
    disc::detail::cub_run(c.policy, "bench", "cub::DeviceSelect::If", 0,
                          [&](void* temp, std::size_t& bytes, unsigned char*) {
                            return cub::DeviceSelect::If(
                                temp, bytes, thrust::counting_iterator<std::uint32_t>(0),
                                c.out.data(), c.count.data(), static_cast<std::int64_t>(c.n),
                                is_even_at{c.v.view()}, c.policy.stream());
                          });
  });
}

#define DISC_SINGLE_BLOCK_BENCH(fn, name) \
  BENCHMARK(fn)                           \
      ->Name(name)                        \
      ->Arg(256)                          \
      ->Arg(4096)                         \
      ->Arg(16384)                        \
      ->Iterations(50)                    \
      ->UseManualTime()                   \
      ->Unit(benchmark::kMicrosecond)
DISC_SINGLE_BLOCK_BENCH(scan_one_block, "single_block/inclusive_scan_x100/one_block");
DISC_SINGLE_BLOCK_BENCH(scan_device_wide, "single_block/inclusive_scan_x100/thrust");
DISC_SINGLE_BLOCK_BENCH(select_one_block, "single_block/select_indices_x100/one_block");
DISC_SINGLE_BLOCK_BENCH(select_device_wide, "single_block/select_indices_x100/cub");
#undef DISC_SINGLE_BLOCK_BENCH

}  // namespace core_single_block_bench
#endif

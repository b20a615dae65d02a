// The CPU cost of enqueueing a parallel loop on CUDA: disc::for_each_index (one kernel launch)
// against thrust::for_each_n on the same stream (CUB's dispatch). Only the enqueueing of 200
// launches is timed (manual time, so the reported time is that of 200 launches); the device runs
// them afterwards, untimed. A frame of the large-scene benchmark makes about 200 such launches
// and is bound by its CPU time. Four fills as four launches against one for_each_indices launch
// give what fusing independent loops saves.
#include "support/harness.hpp"

#include <disc/core/fused.hpp>

#if DISC_HAS_CUDA
#include <thrust/for_each.h>
#include <thrust/iterator/counting_iterator.h>
#include <thrust/system/cuda/execution_policy.h>

#include <chrono>

namespace core_launch_bench {

struct write_index {
  disc::view<std::uint32_t> out;
  DISC_HD void operator()(std::size_t i) const { out[i] = static_cast<std::uint32_t>(i); }
};

template <class Enqueue>
void time_enqueue(benchmark::State& state, const disc::cuda& policy, Enqueue enqueue) {
  constexpr int launches = 200;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    for (int k = 0; k < launches; ++k)
      enqueue();
    const std::chrono::duration<double> took = std::chrono::steady_clock::now() - start;
    state.SetIterationTime(took.count());
    policy.synchronize();
  }
}

void disc_for_each_index(benchmark::State& state) {
  const disc::cuda policy;
  disc::buffer<std::uint32_t, disc::device_memory> out(policy,
                                                       static_cast<std::size_t>(state.range(0)));
  time_enqueue(state, policy,
               [&] { disc::for_each_index(policy, out.size(), write_index{out.view()}); });
}

void thrust_for_each_n(benchmark::State& state) {
  const disc::cuda policy;
  disc::buffer<std::uint32_t, disc::device_memory> out(policy,
                                                       static_cast<std::size_t>(state.range(0)));
  time_enqueue(state, policy, [&] {
    thrust::for_each_n(thrust::cuda::par_nosync.on(policy.stream()),
                       thrust::counting_iterator<std::size_t>(0), out.size(),
                       write_index{out.view()});
  });
}

// Four fills of one size: four launches, or one through for_each_indices.
void four_fills(benchmark::State& state) {
  const disc::cuda policy;
  const auto n = static_cast<std::size_t>(state.range(0));
  disc::buffer<std::uint32_t, disc::device_memory> a(policy, n), b(policy, n), c(policy, n),
      d(policy, n);
  time_enqueue(state, policy, [&] {
    disc::fill(policy, a, 1u);
    disc::fill(policy, b, 2u);
    disc::fill(policy, c, 3u);
    disc::fill(policy, d, 4u);
  });
}

void four_fills_fused(benchmark::State& state) {
  const disc::cuda policy;
  const auto n = static_cast<std::size_t>(state.range(0));
  disc::buffer<std::uint32_t, disc::device_memory> a(policy, n), b(policy, n), c(policy, n),
      d(policy, n);
  time_enqueue(state, policy, [&] {
    disc::for_each_indices(policy, disc::fill_loop(a, 1u), disc::fill_loop(b, 2u),
                           disc::fill_loop(c, 3u), disc::fill_loop(d, 4u));
  });
}

BENCHMARK(four_fills)
    ->Name("launch/four_fills_x200/separate")
    ->Arg(1024)
    ->Arg(300'000)
    ->Iterations(200)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(four_fills_fused)
    ->Name("launch/four_fills_x200/for_each_indices")
    ->Arg(1024)
    ->Arg(300'000)
    ->Iterations(200)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

BENCHMARK(disc_for_each_index)
    ->Name("launch/for_each_index_x200/disc")
    ->Arg(1024)
    ->Arg(300'000)
    ->Iterations(500)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(thrust_for_each_n)
    ->Name("launch/for_each_index_x200/thrust")
    ->Arg(1024)
    ->Arg(300'000)
    ->Iterations(500)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

}  // namespace core_launch_bench
#endif

// Timing for disc benchmarks: CUDA work is timed with events on the policy's stream, host work
// with a steady clock; both report manual time so setup between iterations is excluded.
#pragma once

#include <disc/core.hpp>

#include <benchmark/benchmark.h>

#include <chrono>
#include <string>
#include <type_traits>

namespace disc_bench {

/// For every benchmark iteration: runs `setup()` untimed, then times `run()`.
template <class P, class Setup, class Run>
void timed_loop(benchmark::State& state, const P& policy, Setup&& setup, Run&& run) {
#if DISC_HAS_CUDA
  cudaEvent_t start{}, stop{};
  if constexpr (disc::is_cuda_policy_v<P>) {
    disc::check_cuda(cudaEventCreate(&start), "disc_bench", "cudaEventCreate");
    disc::check_cuda(cudaEventCreate(&stop), "disc_bench", "cudaEventCreate");
  }
#endif
  for (auto _ : state) {
    setup();
    policy.synchronize();
    if constexpr (disc::is_cuda_policy_v<P>) {
#if DISC_HAS_CUDA
      disc::check_cuda(cudaEventRecord(start, policy.stream()), "disc_bench", "cudaEventRecord");
      run();
      disc::check_cuda(cudaEventRecord(stop, policy.stream()), "disc_bench", "cudaEventRecord");
      disc::check_cuda(cudaEventSynchronize(stop), "disc_bench", "cudaEventSynchronize");
      float ms = 0;
      disc::check_cuda(cudaEventElapsedTime(&ms, start, stop), "disc_bench",
                       "cudaEventElapsedTime");
      state.SetIterationTime(ms / 1e3);
#endif
    } else {
      auto t0 = std::chrono::steady_clock::now();
      run();
      policy.synchronize();
      state.SetIterationTime(
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
  }
#if DISC_HAS_CUDA
  if constexpr (disc::is_cuda_policy_v<P>) {
    cudaEventDestroy(start);
    cudaEventDestroy(stop);
  }
#endif
}

/// The policy's name for benchmark labels.
template <class P>
const char* backend_name() {
  return disc::is_cuda_policy_v<P> ? "cuda" : "host";
}

}  // namespace disc_bench

namespace disc_bench {

/// Registers `f(state, policy)` as "name/host" and, in a CUDA build, "name/cuda", both with
/// manual time in milliseconds; `configure(benchmark*)` or `configure(benchmark*, policy)` adds
/// arguments to each.
template <class F, class Configure>
int register_backends(const char* name, F f, Configure configure) {
  auto add = [&](auto policy, const char* backend) {
    auto* b = benchmark::RegisterBenchmark((std::string(name) + "/" + backend).c_str(),
                                           [f, policy](benchmark::State& s) { f(s, policy); });
    b->UseManualTime()->Unit(benchmark::kMillisecond);
    if constexpr (std::is_invocable_v<Configure, benchmark::internal::Benchmark*,
                                      decltype(policy)>) {
      configure(b, policy);  // arguments that depend on the backend
    } else {
      configure(b);
    }
  };
  add(disc::host{}, "host");
#if DISC_HAS_CUDA
  add(disc::cuda{}, "cuda");
#endif
  return 0;
}

}  // namespace disc_bench

/// Registers the function template `fn(state, policy)` for every backend of the build.
#define DISC_BENCH_BACKENDS(fn, configure)                                           \
  [[maybe_unused]] static const int fn##_registered = disc_bench::register_backends( \
      #fn, [](benchmark::State& state, const auto& policy) { fn(state, policy); }, configure)

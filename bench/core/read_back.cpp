// The wall time of one host round trip on CUDA: a kernel leaves a count in memory and the host
// reads it. A frame of the large-scene benchmark makes about 45 of them (a count that sizes the
// next buffer), and each drains the stream. Three ways to read the count:
//   pageable: cudaMemcpyAsync into a stack variable, then cudaStreamSynchronize (what
//             detail::cub_value and to_host did up to session 18);
//   pinned:   the same copy into page-locked memory (cudaMallocHost);
//   mapped:   the kernel writes the count straight into mapped page-locked memory, no copy.
// 200 round trips per iteration (manual time: the steady clock over all of them).
#include "support/harness.hpp"

#include <disc/core/fused.hpp>

#if DISC_HAS_CUDA
#include <chrono>
#include <cstdint>

namespace core_read_back_bench {

struct write_count {
  std::uint32_t* out;
  std::uint32_t value;
  DISC_HD void operator()(std::size_t) const { *out = value; }
};

struct pinned_word {
  std::uint32_t* p = nullptr;
  explicit pinned_word(unsigned flags) {
    disc::check_cuda(cudaHostAlloc(reinterpret_cast<void**>(&p), sizeof(std::uint32_t), flags),
                     "read_back bench", "cudaHostAlloc");
  }
  pinned_word(const pinned_word&) = delete;
  pinned_word& operator=(const pinned_word&) = delete;
  ~pinned_word() { cudaFreeHost(p); }
};

// `read(k)` enqueues round trip k's kernel and returns the count it read back.
template <class Read>
void time_round_trips(benchmark::State& state, Read read) {
  constexpr int trips = 200;
  for (auto _ : state) {
    std::uint32_t sum = 0;
    const auto start = std::chrono::steady_clock::now();
    for (int k = 0; k < trips; ++k)
      sum += read(static_cast<std::uint32_t>(k));
    const std::chrono::duration<double> took = std::chrono::steady_clock::now() - start;
    state.SetIterationTime(took.count());
    if (sum != trips * (trips - 1) / 2) state.SkipWithError("a read-back returned a wrong value");
  }
}

// Kernels per round trip: 1 (a bare count) or 4 (three loops, then the count).
void enqueue_work(const disc::cuda& policy, disc::view<std::uint32_t> scratch, int kernels) {
  for (int j = 1; j < kernels; ++j)
    disc::fill(policy, scratch, static_cast<std::uint32_t>(j));
}

void pageable(benchmark::State& state) {
  const disc::cuda policy;
  disc::buffer<std::uint32_t, disc::device_memory> count(policy, 1), scratch(policy, 4096);
  const int kernels = static_cast<int>(state.range(0));
  time_round_trips(state, [&](std::uint32_t k) {
    enqueue_work(policy, scratch.view(), kernels);
    disc::for_each_index(policy, 1, write_count{count.data(), k});
    std::uint32_t v = 0;
    disc::check_cuda(
        cudaMemcpyAsync(&v, count.data(), sizeof v, cudaMemcpyDeviceToHost, policy.stream()),
        "read_back bench", "cudaMemcpyAsync");
    policy.synchronize();
    return v;
  });
}

void pinned(benchmark::State& state) {
  const disc::cuda policy;
  disc::buffer<std::uint32_t, disc::device_memory> count(policy, 1), scratch(policy, 4096);
  const pinned_word host(cudaHostAllocDefault);
  const int kernels = static_cast<int>(state.range(0));
  time_round_trips(state, [&](std::uint32_t k) {
    enqueue_work(policy, scratch.view(), kernels);
    disc::for_each_index(policy, 1, write_count{count.data(), k});
    disc::check_cuda(cudaMemcpyAsync(host.p, count.data(), sizeof(std::uint32_t),
                                     cudaMemcpyDeviceToHost, policy.stream()),
                     "read_back bench", "cudaMemcpyAsync");
    policy.synchronize();
    return *host.p;
  });
}

void mapped(benchmark::State& state) {
  const disc::cuda policy;
  disc::buffer<std::uint32_t, disc::device_memory> scratch(policy, 4096);
  const pinned_word host(cudaHostAllocMapped);
  const int kernels = static_cast<int>(state.range(0));
  time_round_trips(state, [&](std::uint32_t k) {
    enqueue_work(policy, scratch.view(), kernels);
    disc::for_each_index(policy, 1, write_count{host.p, k});
    policy.synchronize();
    return *static_cast<volatile std::uint32_t*>(host.p);
  });
}

BENCHMARK(pageable)
    ->Name("read_back_x200/pageable")
    ->Arg(1)
    ->Arg(4)
    ->Iterations(100)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(pinned)
    ->Name("read_back_x200/pinned")
    ->Arg(1)
    ->Arg(4)
    ->Iterations(100)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(mapped)
    ->Name("read_back_x200/mapped")
    ->Arg(1)
    ->Arg(4)
    ->Iterations(100)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

}  // namespace core_read_back_bench
#endif

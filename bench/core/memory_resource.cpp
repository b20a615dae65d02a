// The CPU cost of the scratch allocations that disc's bulk calls make on CUDA: a
// cudaMallocAsync / cudaFreeAsync pair from the pool against the caching resource in front of
// it. The frame of the large-scene benchmark is bound by such CPU time (docs/benchmarks.md).
#include "support/harness.hpp"

#if DISC_HAS_CUDA
#include <array>

namespace core_memory_resource_bench {

template <class Resource>
void alloc_free_pairs(benchmark::State& state, Resource& resource) {
  // The mix of one integrate: many small temporaries, a few frame-sized buffers.
  constexpr std::array<std::size_t, 8> sizes = {256,     1'000,   4'096,     20'000,
                                                100'000, 500'000, 1'228'800, 3'686'400};
  std::array<void*, sizes.size()> blocks{};
  const cudaStream_t stream = cudaStreamPerThread;
  for (auto _ : state) {
    for (std::size_t i = 0; i < sizes.size(); ++i)
      blocks[i] = resource.allocate(sizes[i], stream);
    for (std::size_t i = 0; i < sizes.size(); ++i)
      resource.deallocate(blocks[i], sizes[i], stream);
  }
  disc::check_cuda(cudaStreamSynchronize(stream), "bench", "cudaStreamSynchronize");
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(sizes.size()));
}

void async_pool(benchmark::State& state) {
  static disc::async_memory_resource pool;
  alloc_free_pairs(state, pool);
}
void caching(benchmark::State& state) {
  static disc::async_memory_resource pool;
  static disc::caching_device_resource cache(&pool);
  alloc_free_pairs(state, cache);
}

BENCHMARK(async_pool)
    ->Name("memory_resource/8_alloc_free_pairs/async_pool")
    ->Iterations(20'000)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(caching)
    ->Name("memory_resource/8_alloc_free_pairs/caching")
    ->Iterations(20'000)
    ->Unit(benchmark::kMicrosecond);

}  // namespace core_memory_resource_bench
#endif

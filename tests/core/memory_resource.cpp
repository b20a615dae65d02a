// caching_device_resource against a model of its upstream, and the default resource on a device.
#include "../support/test_support.hpp"

#if DISC_HAS_CUDA
#include <algorithm>
#include <cstdint>
#include <map>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

namespace core_memory_resource_test {

// An upstream that never touches memory: it hands out fake, distinct addresses, records every
// call, and fails when its byte budget would be exceeded.
class recording_resource final : public disc::device_memory_resource {
 public:
  struct block {
    std::size_t bytes;
    cudaStream_t stream;
  };
  explicit recording_resource(std::size_t budget = ~std::size_t{0}) : budget_(budget) {}

  template <class F>
  auto locked(F f) const {
    std::lock_guard lock(mutex_);
    return f();
  }
  std::size_t allocations() const {
    return locked([&] { return allocations_; });
  }
  std::size_t frees() const {
    return locked([&] { return frees_; });
  }
  std::size_t live_bytes() const {
    return locked([&] { return live_bytes_; });
  }
  std::size_t bad_frees() const {
    return locked([&] { return bad_frees_; });
  }
  std::vector<cudaStream_t> free_streams() const {
    return locked([&] { return free_streams_; });
  }
  std::size_t last_bytes() const {
    return locked([&] { return last_bytes_; });
  }

 private:
  void* do_allocate(std::size_t bytes, cudaStream_t stream) override {
    std::lock_guard lock(mutex_);
    if (live_bytes_ + bytes > budget_) throw disc::error("recording_resource", "out of budget");
    next_ += (bytes + 4095) / 4096 * 4096 + 4096;
    void* p = reinterpret_cast<void*>(next_);
    live_.emplace(p, block{bytes, stream});
    live_bytes_ += bytes;
    last_bytes_ = bytes;
    ++allocations_;
    return p;
  }
  void do_deallocate(void* p, std::size_t bytes, cudaStream_t stream) noexcept override {
    std::lock_guard lock(mutex_);
    auto it = live_.find(p);
    if (it == live_.end() || it->second.bytes != bytes) {
      ++bad_frees_;
      return;
    }
    live_bytes_ -= bytes;
    live_.erase(it);
    free_streams_.push_back(stream);
    ++frees_;
  }

  mutable std::mutex mutex_;
  std::size_t budget_;
  std::uintptr_t next_ = 0x10000000;
  std::map<void*, block> live_;
  std::size_t live_bytes_ = 0, allocations_ = 0, frees_ = 0, bad_frees_ = 0, last_bytes_ = 0;
  std::vector<cudaStream_t> free_streams_;
};

cudaStream_t fake_stream(std::uintptr_t i) {
  return reinterpret_cast<cudaStream_t>(0x1000 + i);
}

}  // namespace core_memory_resource_test

TEST_CASE("caching_device_resource reuses a block on its stream only", "[core][cuda]") {
  using core_memory_resource_test::fake_stream;
  core_memory_resource_test::recording_resource up;
  disc::caching_device_resource cache(&up);
  const cudaStream_t s = cudaStreamPerThread;

  REQUIRE(cache.allocate(0, s) == nullptr);
  REQUIRE(up.allocations() == 0);
  void* p = cache.allocate(1000, s);
  REQUIRE(up.last_bytes() == 1024);  // rounded up to its class
  cache.deallocate(p, 1000, s);
  REQUIRE(cache.cached_bytes() == 1024);
  REQUIRE(up.frees() == 0);
  REQUIRE(cache.allocate(600, s) == p);  // same class, same stream: no upstream call
  REQUIRE(up.allocations() == 1);
  void* q = cache.allocate(1, s);  // the smallest class is 256 bytes
  REQUIRE(up.last_bytes() == 256);
  REQUIRE(q != p);

  // Explicit streams pass straight through by default.
  void* e = cache.allocate(1000, fake_stream(1));
  REQUIRE(up.last_bytes() == 1000);
  cache.deallocate(e, 1000, fake_stream(1));
  REQUIRE(up.frees() == 1);
  REQUIRE(up.free_streams().back() == fake_stream(1));

  // Another host thread's per-thread stream is another stream: it does not get this one's block.
  cache.deallocate(p, 600, s);
  void* other = nullptr;
  std::thread([&] {
    other = cache.allocate(1000, s);
    cache.deallocate(other, 1000, s);
  }).join();
  REQUIRE(other != p);
  REQUIRE(cache.allocate(1000, s) == p);
  cache.deallocate(p, 1000, s);
  cache.deallocate(q, 1, s);

  // release() orders the frees of implicit-stream blocks on the legacy stream.
  cache.release();
  REQUIRE(cache.cached_bytes() == 0);
  REQUIRE(up.live_bytes() == 0);
  REQUIRE(up.bad_frees() == 0);
  const auto streams = up.free_streams();
  REQUIRE(std::count(streams.begin(), streams.end(), cudaStreamLegacy) == 3);
}

TEST_CASE("caching_device_resource with explicit streams, limits and a failing upstream",
          "[core][cuda]") {
  using core_memory_resource_test::fake_stream;
  core_memory_resource_test::recording_resource up(1 << 20);
  disc::caching_device_resource::options o;
  o.cache_explicit_streams = true;
  o.max_cached_bytes = 1 << 14;
  o.max_block_bytes = 1 << 12;
  disc::caching_device_resource cache(&up, o);
  disc_test::require_disc_error([] { disc::caching_device_resource(nullptr); },
                                "upstream must not be null");

  void* a = cache.allocate(3000, fake_stream(1));
  cache.deallocate(a, 3000, fake_stream(1));
  REQUIRE(cache.cached_bytes() == 4096);
  void* b = cache.allocate(3000, fake_stream(2));  // another stream: a fresh block
  REQUIRE(b != a);
  cache.deallocate(b, 3000, fake_stream(2));
  void* big = cache.allocate(5000, fake_stream(1));  // over max_block_bytes: not cached
  REQUIRE(up.last_bytes() == 5000);
  cache.deallocate(big, 5000, fake_stream(1));
  REQUIRE(cache.cached_bytes() == 8192);

  // release(stream) returns that stream's blocks, ordered on it.
  const auto frees = up.frees();
  cache.release(fake_stream(1));
  REQUIRE(up.frees() == frees + 1);
  REQUIRE(up.free_streams().back() == fake_stream(1));
  REQUIRE(cache.cached_bytes() == 4096);

  // Past max_cached_bytes a freed block goes upstream, with the size it was taken with.
  std::vector<void*> blocks;
  for (int i = 0; i < 6; ++i)
    blocks.push_back(cache.allocate(4096, fake_stream(3)));
  for (void* p : blocks)
    cache.deallocate(p, 4096, fake_stream(3));
  REQUIRE(cache.cached_bytes() == 1 << 14);
  REQUIRE(up.bad_frees() == 0);

  // The upstream is full of cached blocks: a request it refuses empties the cache and succeeds.
  void* fill = cache.allocate(1'000'000, fake_stream(4));
  void* retry = cache.allocate(40'000, fake_stream(4));
  REQUIRE(retry != nullptr);
  REQUIRE(cache.cached_bytes() == 0);
  // What the upstream cannot give at all still fails, and the cache stays usable.
  disc_test::require_disc_error([&] { (void)cache.allocate(1'000'000, fake_stream(4)); },
                                "out of budget");
  cache.deallocate(retry, 40'000, fake_stream(4));
  cache.deallocate(fill, 1'000'000, fake_stream(4));
  cache.release();
  REQUIRE(up.live_bytes() == 0);
  REQUIRE(up.bad_frees() == 0);
}

TEST_CASE("caching_device_resource never gives one block to two users", "[core][cuda]") {
  using core_memory_resource_test::fake_stream;
  core_memory_resource_test::recording_resource up;
  disc::caching_device_resource::options o;
  o.cache_explicit_streams = true;
  o.max_cached_bytes = 1 << 20;
  o.max_block_bytes = 1 << 16;
  disc::caching_device_resource cache(&up, o);
  const cudaStream_t streams[] = {cudaStreamPerThread, fake_stream(1), fake_stream(2)};
  struct live_block {
    std::size_t bytes;
    cudaStream_t stream;
  };
  std::map<void*, live_block> live;
  std::mt19937 rng(7);
  const std::size_t sizes[] = {0, 1, 255, 256, 257, 4096, 65'536, 65'537, 200'000};
  for (int step = 0; step < 20'000; ++step) {
    if (live.empty() || rng() % 2 == 0) {
      const std::size_t bytes = rng() % 3 == 0 ? sizes[rng() % std::size(sizes)] : rng() % 100'000;
      const cudaStream_t s = streams[rng() % 3];
      void* p = cache.allocate(bytes, s);
      if (bytes == 0) {
        REQUIRE(p == nullptr);
        continue;
      }
      REQUIRE(live.emplace(p, live_block{bytes, s}).second);  // not handed out twice
    } else {
      auto it = std::next(live.begin(), static_cast<long>(rng() % live.size()));
      cache.deallocate(it->first, it->second.bytes, it->second.stream);
      live.erase(it);
    }
  }
  REQUIRE(cache.cached_bytes() <= o.max_cached_bytes);
  for (auto& [p, b] : live)
    cache.deallocate(p, b.bytes, b.stream);
  cache.release();
  REQUIRE(up.live_bytes() == 0);
  REQUIRE(up.bad_frees() == 0);
  REQUIRE(up.allocations() == up.frees());
}

TEST_CASE("the default device resource caches, and its reused blocks hold their data",
          "[core][cuda]") {
  REQUIRE(dynamic_cast<disc::caching_device_resource*>(disc::default_device_resource()) != nullptr);
  const disc::cuda policy;
  std::mt19937 rng(3);
  // Buffers of changing sizes, each written and read back while earlier ones are freed on the
  // stream: a block reused too early would show another buffer's values.
  std::vector<disc::buffer<std::uint32_t, disc::device_memory>> kept;
  for (std::uint32_t round = 0; round < 300; ++round) {
    const std::size_t n = 1 + rng() % 50'000;
    disc::buffer<std::uint32_t, disc::device_memory> b(policy, n);
    disc::sequence(policy, b, round * 100'000u);
    if (round % 7 == 0) kept.push_back(std::move(b));
    if (kept.size() > 4) kept.erase(kept.begin());
    for (auto& k : kept) {
      const auto host = disc::to_host(policy, k);
      const std::uint32_t start = host.front();
      for (std::size_t i = 0; i < host.size(); ++i)
        REQUIRE(host[i] == start + i);
    }
  }
}
#endif

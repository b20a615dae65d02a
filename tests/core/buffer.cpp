// Buffers, views, policies, memory resources and host<->device copies.
#include "../support/test_support.hpp"

#include <atomic>
#include <cstring>
#include <memory_resource>
#include <numeric>

namespace core_buffer_test {

/// A host resource that fails every allocation after the first `budget` ones.
class failing_host_resource final : public std::pmr::memory_resource {
 public:
  explicit failing_host_resource(int budget) : budget_(budget) {}
  int allocations = 0;

 private:
  void* do_allocate(std::size_t bytes, std::size_t align) override {
    if (allocations++ >= budget_) throw std::bad_alloc();
    return std::pmr::new_delete_resource()->allocate(bytes, align);
  }
  void do_deallocate(void* p, std::size_t bytes, std::size_t align) override {
    std::pmr::new_delete_resource()->deallocate(p, bytes, align);
  }
  bool do_is_equal(const memory_resource& other) const noexcept override { return this == &other; }
  int budget_;
};

}  // namespace core_buffer_test

using namespace core_buffer_test;

TEST_CASE("views are trivially copyable spans that convert to const", "[core]") {
  std::vector<int> v = {1, 2, 3, 4};
  disc::view<int> a = v;
  disc::view<const int> c = a;
  STATIC_REQUIRE(std::is_trivially_copyable_v<disc::view<const int>>);
  REQUIRE(c.size() == 4);
  REQUIRE(c[2] == 3);
  REQUIRE(a.subview(1, 2).size() == 2);
  REQUIRE(a.subview(1, 2)[0] == 2);
  REQUIRE(a.first(3).end() == v.data() + 3);
  REQUIRE(disc::view<int>().empty());
  REQUIRE(c.span().size_bytes() == 4 * sizeof(int));
}

TEMPLATE_TEST_CASE("buffers allocate, move, resize and round-trip through the host", "[core]",
                   DISC_TEST_POLICIES) {
  auto policy = disc_test::make_policy<TestType>();
  using M = disc::memory_space_t<TestType>;
  disc::buffer<int, M> empty(policy, 0);
  REQUIRE(empty.empty());
  REQUIRE(empty.data() == nullptr);
  REQUIRE(disc::to_host(policy, empty).empty());

  std::vector<int> host(1000);
  std::iota(host.begin(), host.end(), -500);
  auto b = disc::to_buffer(policy, host);
  REQUIRE(b.size() == 1000);
  REQUIRE(disc::to_host(policy, b) == host);

  disc::buffer<int, M> moved = std::move(b);
  REQUIRE(b.empty());  // NOLINT(bugprone-use-after-move): moved-from state is specified
  REQUIRE(moved.size() == 1000);

  moved.resize(policy, 10);
  REQUIRE(disc::to_host(policy, moved) == std::vector<int>(host.begin(), host.begin() + 10));
  moved.resize(policy, 20);
  auto grown = disc::to_host(policy, moved);
  REQUIRE(std::vector<int>(grown.begin(), grown.begin() + 10)
          == std::vector<int>(host.begin(), host.begin() + 10));

  // `keep`: only the used prefix moves; a keep past either size is clamped.
  auto used = disc::to_buffer(policy, host);
  used.resize(policy, 1500, 7);
  REQUIRE(used.size() == 1500);
  auto prefix = disc::to_host(policy, used);
  REQUIRE(std::vector<int>(prefix.begin(), prefix.begin() + 7)
          == std::vector<int>(host.begin(), host.begin() + 7));
  used.resize(policy, 3, 100);
  REQUIRE(disc::to_host(policy, used) == std::vector<int>(host.begin(), host.begin() + 3));
  used.resize(policy, 8, 0);
  REQUIRE(used.size() == 8);

  // Within the allocation nothing moves or is copied: a cut to a compaction's count and a
  // regrow keep the storage and the prefix; past it the buffer moves with `keep` elements.
  auto cut = disc::to_buffer(policy, host);
  const int* storage = cut.data();
  cut.resize(policy, 5);
  REQUIRE(cut.data() == storage);
  REQUIRE(disc::to_host(policy, cut) == std::vector<int>(host.begin(), host.begin() + 5));
  cut.resize(policy, 1000);
  REQUIRE(cut.data() == storage);
  const auto regrown = disc::to_host(policy, cut);
  REQUIRE(std::vector<int>(regrown.begin(), regrown.begin() + 5)
          == std::vector<int>(host.begin(), host.begin() + 5));
  cut.resize(policy, 1001, 5);
  REQUIRE(cut.size() == 1001);
  const auto moved_on = disc::to_host(policy, cut);
  REQUIRE(std::vector<int>(moved_on.begin(), moved_on.begin() + 5)
          == std::vector<int>(host.begin(), host.begin() + 5));
  cut.resize(policy, 0);
  REQUIRE(cut.empty());

  std::vector<int> back(10, 0);
  disc::copy_any(policy, moved.view().first(10), disc::view<int>(back));
  policy.synchronize();
  REQUIRE(back == std::vector<int>(host.begin(), host.begin() + 10));
  disc_test::require_disc_error([&] { disc::copy_any(policy, moved, disc::view<int>(back)); },
                                "disc::copy_any: src has 20 elements but dst has 10");
}

TEST_CASE("host policies check their arguments and honour the thread count", "[core]") {
  disc_test::require_disc_error([] { disc::host(-1); }, "disc::host: thread count must be >= 0");
  disc_test::require_disc_error([] { disc::host(1, nullptr); }, "memory resource must not be null");
  STATIC_REQUIRE(disc::execution_policy<disc::host>);
  STATIC_REQUIRE(!disc::execution_policy<int>);
  STATIC_REQUIRE(disc::policy_for<disc::host, disc::host_memory>);
  STATIC_REQUIRE(!disc::policy_for<disc::host, disc::device_memory>);

  auto keys = disc_test::random_integers<std::uint64_t>(100'000, 42, 0, 1000);
  auto one = keys, two = keys;
  disc::sort(disc::host(1), one);
  disc::sort(disc::host(2), two);
  std::sort(keys.begin(), keys.end());
  REQUIRE(one == keys);
  REQUIRE(two == keys);
  for (int threads : {1, 2, 3}) {
    std::atomic<int> team{0};
    disc::for_each_index(disc::host(threads), 1000, [&](std::size_t) {
      int t = omp_get_num_threads();
      int seen = team.load();
      while (t > seen && !team.compare_exchange_weak(seen, t)) {
      }
    });
    REQUIRE(team.load() == threads);
  }
}

TEST_CASE("allocation failures become disc::error, also for algorithm temporaries", "[core]") {
  failing_host_resource none(0);
  disc_test::require_disc_error(
      [&] { disc::buffer<int, disc::host_memory>(disc::host(0, &none), 16); },
      "disc::buffer: allocating 64 bytes of host memory failed");

  // copy_if needs temporaries outside any parallel region: the first allocation (the buffer)
  // succeeds, the temporaries fail, and the call reports it.
  failing_host_resource one(1);
  disc::host policy(0, &one);
  disc::buffer<std::uint64_t, disc::host_memory> keys(policy, 1'000'000);
  disc::sequence(policy, keys);
  disc_test::require_disc_error(
      [&] { disc::copy_if(policy, keys, keys, [](std::uint64_t k) { return k % 3 == 0; }); },
      "disc::copy_if: out of memory for algorithm temporaries");
  // A sort's per-thread scratch comes from the global heap, so it still works.
  disc::sort(policy, keys, std::greater<>{});
  REQUIRE(keys[0] == 999'999);
}

#if DISC_HAS_CUDA
namespace core_buffer_test {
class failing_device_resource final : public disc::device_memory_resource {
  void* do_allocate(std::size_t, cudaStream_t) override {
    throw disc::error("failing_device_resource", "out of budget");
  }
  void do_deallocate(void*, std::size_t, cudaStream_t) noexcept override {}
};
}  // namespace core_buffer_test

TEST_CASE("cuda policy errors name the call", "[core][cuda]") {
  core_buffer_test::failing_device_resource failing;
  disc::cuda policy(cudaStreamPerThread, &failing);
  disc_test::require_disc_error([&] { disc::buffer<int, disc::device_memory>(policy, 16); },
                                "out of budget");
  disc_test::require_disc_error([] { disc::cuda(nullptr, nullptr); },
                                "memory resource must not be null");
  STATIC_REQUIRE(disc::policy_for<disc::cuda, disc::device_memory>);
}

TEST_CASE("host and cuda give identical sort_by_key and reduce_by_key", "[core][cuda]") {
  auto keys = disc_test::random_integers<std::uint64_t>(3'000'000, 9, 0, 100'000);
  auto values = disc_test::random_integers<std::uint32_t>(keys.size(), 10, 0, 1000);
  auto run = [&](const auto& policy) {
    auto k = disc::to_buffer(policy, keys);
    auto v = disc::to_buffer(policy, values);
    disc::sort_by_key(policy, k, v);
    using M = disc::memory_space_t<decltype(policy)>;
    disc::buffer<std::uint64_t, M> ko(policy, keys.size());
    disc::buffer<std::uint32_t, M> vo(policy, keys.size());
    auto n = disc::reduce_by_key(policy, k, v, ko, vo);
    auto hk = disc::to_host(policy, ko);
    auto hv = disc::to_host(policy, vo);
    hk.resize(n);
    hv.resize(n);
    return std::make_tuple(disc::to_host(policy, k), disc::to_host(policy, v), hk, hv);
  };
  REQUIRE(run(disc::host{}) == run(disc::cuda{}));
}
#endif

TEST_CASE("caching_host_resource reuses large blocks and respects its limit", "[core]") {
  disc::caching_host_resource cache(std::size_t{1} << 20);
  void* a = cache.allocate(100'000, 8);
  std::memset(a, 1, 100'000);
  cache.deallocate(a, 100'000, 8);
  REQUIRE(cache.cached_bytes() == 131072);  // rounded up to a power of two
  void* b = cache.allocate(120'000, 16);    // same block size: the cached block comes back
  REQUIRE(b == a);
  REQUIRE(cache.cached_bytes() == 0);
  void* small = cache.allocate(100, 8);  // below the cached size: straight upstream
  cache.deallocate(small, 100, 8);
  REQUIRE(cache.cached_bytes() == 0);
  void* big = cache.allocate(std::size_t{3} << 20, 8);  // over the limit: freed upstream
  cache.deallocate(big, std::size_t{3} << 20, 8);
  REQUIRE(cache.cached_bytes() == 0);
  cache.deallocate(b, 120'000, 16);
  REQUIRE(cache.cached_bytes() == 131072);
  cache.release();
  REQUIRE(cache.cached_bytes() == 0);
  REQUIRE(disc::host{}.resource() == disc::default_host_resource());
}

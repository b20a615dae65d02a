// The free-block bookkeeping of the caching resources against a model of it.
#include "../support/test_support.hpp"

#include <disc/core/detail/block_cache.hpp>

#include <algorithm>
#include <cstdint>
#include <map>
#include <tuple>
#include <vector>

namespace core_block_cache_test {

struct kept {
  int key;
  void* p;
  std::size_t bytes;
  auto operator<=>(const kept&) const = default;
};

/// What the cache must hold: per key, its blocks in the order they were put.
struct model {
  std::size_t budget;
  std::map<int, std::vector<kept>> blocks;
  std::size_t bytes = 0;

  bool put(int key, void* p, std::size_t n) {
    if (bytes + n > budget) return false;
    blocks[key].push_back({key, p, n});
    bytes += n;
    return true;
  }
  void* take(int key) {
    auto& v = blocks[key];
    if (v.empty()) return nullptr;
    const kept b = v.back();
    v.pop_back();
    bytes -= b.bytes;
    return b.p;
  }
  template <class Select>
  std::vector<kept> drain(Select select) {
    std::vector<kept> out;
    for (auto& [key, v] : blocks) {
      if (!select(key)) continue;
      for (const kept& b : v)
        bytes -= b.bytes;
      out.insert(out.end(), v.begin(), v.end());
      v.clear();
    }
    return out;
  }
};

}  // namespace core_block_cache_test

TEST_CASE("block_cache takes the last block kept under a key, within its budget", "[core]") {
  using core_block_cache_test::kept;
  const std::size_t budget = GENERATE(std::size_t{0}, std::size_t{4096}, std::size_t{1} << 16);
  disc::detail::block_cache<int> cache(budget);
  core_block_cache_test::model m{budget, {}};
  std::mt19937 rng(static_cast<std::uint32_t>(budget) + 11);
  std::uintptr_t next = 0x10000;
  REQUIRE(cache.take(0) == nullptr);  // empty
  for (int step = 0; step < 20000; ++step) {
    const int key = static_cast<int>(rng() % 7);
    const auto op = rng() % 16;
    if (op < 8) {
      const std::size_t bytes = std::size_t{256} << (rng() % 6);
      void* p = reinterpret_cast<void*>(next += 0x10000);
      REQUIRE(cache.put(key, p, bytes) == m.put(key, p, bytes));
    } else if (op < 15) {
      REQUIRE(cache.take(key) == m.take(key));
    } else {
      const int parity = static_cast<int>(rng() % 3);  // 2 drains everything
      const auto select = [&](int k) {
        return parity == 2 || k % 2 == parity;
      };
      std::vector<kept> given;
      cache.drain(select, [&](int k, void* p, std::size_t n) { given.push_back({k, p, n}); });
      auto expected = m.drain(select);
      std::sort(given.begin(), given.end());
      std::sort(expected.begin(), expected.end());
      REQUIRE(given == expected);
    }
    REQUIRE(cache.cached_bytes() == m.bytes);
  }
}

TEST_CASE("block_cache keeps equal blocks apart and gives each back once", "[core]") {
  disc::detail::block_cache<int> cache(~std::size_t{0});
  int storage[4] = {};
  for (int& s : storage)
    REQUIRE(cache.put(1, &s, 256));  // one key, four blocks
  REQUIRE(cache.take(2) == nullptr);
  REQUIRE(cache.take(1) == &storage[3]);
  REQUIRE(cache.take(1) == &storage[2]);
  REQUIRE(cache.cached_bytes() == 512);
  std::vector<void*> given;
  cache.drain([](int) { return true; }, [&](int, void* p, std::size_t) { given.push_back(p); });
  std::sort(given.begin(), given.end());
  REQUIRE(given == std::vector<void*>{&storage[0], &storage[1]});
  REQUIRE(cache.cached_bytes() == 0);
  REQUIRE(cache.take(1) == nullptr);  // the drained key's entry is gone, and it comes back
  REQUIRE(cache.put(1, &storage[0], 256));
  REQUIRE(cache.take(1) == &storage[0]);
}

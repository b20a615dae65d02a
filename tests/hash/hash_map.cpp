// disc::hash_map against std::unordered_map on random and adversarial key sets.
#include "../support/test_support.hpp"

#include <disc/hash.hpp>

#include <algorithm>
#include <map>
#include <unordered_map>
#include <unordered_set>

namespace hash_map_test {

using disc_test::make_policy;
using disc_test::on;
using disc_test::random_integers;

template <class P, class K = std::uint64_t, class V = std::uint32_t, class H = disc::murmur_hash,
          class Pr = disc::linear_probing>
using map_t = disc::hash_map<K, V, disc::memory_space_t<P>, H, Pr>;

/// Every key lands on the same home slot: the worst case for any probing scheme.
struct constant_hash {
  DISC_HD std::uint64_t operator()(std::uint64_t) const { return 42; }
};

struct bit_or {
  DISC_HD std::uint32_t operator()(std::uint32_t a, std::uint32_t b) const { return a | b; }
};

/// The map's content as a sorted std::map, read back through retrieve_all.
template <class P, class Map>
auto content(const P& policy, Map& map) {
  auto [k, v] = map.retrieve_all(policy);
  auto hk = disc::to_host(policy, k);
  auto hv = disc::to_host(policy, v);
  std::map<typename Map::key_type, typename Map::mapped_type> out;
  for (std::size_t i = 0; i < hk.size(); ++i)
    REQUIRE(out.emplace(hk[i], hv[i]).second);
  return out;
}

/// Checks find on every reference key and on keys known to be absent.
template <class P, class Map, class K, class V>
void check_find(const P& policy, Map& map, const std::unordered_map<K, V>& want,
                const std::vector<K>& absent) {
  std::vector<K> keys;
  for (auto& [k, v] : want)
    keys.push_back(k);
  keys.insert(keys.end(), absent.begin(), absent.end());
  auto dk = disc::to_buffer(policy, keys);
  disc::buffer<V, disc::memory_space_t<P>> dv(policy, keys.size());
  map.find(policy, dk, dv);
  auto got = disc::to_host(policy, dv);
  std::size_t mismatches = 0;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    auto it = want.find(keys[i]);
    V expected = it == want.end() ? map.sentinels().empty_value : it->second;
    mismatches += got[i] != expected;
  }
  REQUIRE(mismatches == 0);
  disc::buffer<std::uint8_t, disc::memory_space_t<P>> present(policy, keys.size());
  map.contains(policy, dk, present);
  auto got_present = disc::to_host(policy, present);
  for (std::size_t i = 0; i < keys.size(); ++i)
    mismatches += got_present[i] != (want.count(keys[i]) ? 1 : 0);
  REQUIRE(mismatches == 0);
  REQUIRE(map.size(policy) == want.size());
}

}  // namespace hash_map_test

using namespace hash_map_test;

TEMPLATE_TEST_CASE("hash_map insert and find match std::unordered_map", "[hash]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  for (std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{1000}, std::size_t{200'000}}) {
    CAPTURE(n);
    auto keys = random_integers<std::uint64_t>(n, n + 3, 0, ~std::uint64_t(0) - 3);
    auto values = random_integers<std::uint32_t>(n, n + 4, 0, 1u << 30);
    std::unordered_map<std::uint64_t, std::uint32_t> want;
    for (std::size_t i = 0; i < n; ++i)
      want.emplace(keys[i], values[i]);  // first value wins
    map_t<TestType> map(policy);
    // Insert in two halves: keys of the first half keep their value in the second.
    auto dk = disc::to_buffer(policy, keys);
    auto dv = disc::to_buffer(policy, values);
    std::size_t half = n / 2;
    std::size_t fresh = map.insert(policy, dk.view().first(half), dv.view().first(half));
    fresh +=
        map.insert(policy, dk.view().subview(half, n - half), dv.view().subview(half, n - half));
    REQUIRE(fresh == want.size());
    REQUIRE(map.capacity() * map.max_load_factor() >= static_cast<double>(want.size()));
    // Within the first half duplicates are unlikely at 64 bits, so values are exact.
    check_find(policy, map, want, random_integers<std::uint64_t>(1000, 99, 0, 1ull << 40));
    REQUIRE(content(policy, map)
            == std::map<std::uint64_t, std::uint32_t>(want.begin(), want.end()));
  }
}

TEMPLATE_TEST_CASE("hash_map handles adversarial key sets", "[hash]", DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  SECTION("one key repeated 10^6 times ends with one of its values") {
    std::vector<std::uint64_t> keys(1'000'000, 12345);
    std::vector<std::uint32_t> values(keys.size());
    std::iota(values.begin(), values.end(), 0u);
    map_t<TestType> map(policy, 1);
    REQUIRE(map.insert(policy, on(policy, keys), on(policy, values)) == 1);
    REQUIRE(map.size(policy) == 1);
    auto c = content(policy, map);
    REQUIRE(c.size() == 1);
    REQUIRE(c.begin()->second < keys.size());
  }
  SECTION("sequential keys and the largest non-reserved keys") {
    std::vector<std::uint64_t> keys(100'000);
    std::iota(keys.begin(), keys.end(), 0);
    for (std::uint64_t k = 0; k < 64; ++k)
      keys.push_back(~std::uint64_t(0) - 3 - k);
    std::vector<std::uint32_t> values(keys.size());
    std::iota(values.begin(), values.end(), 7u);
    std::unordered_map<std::uint64_t, std::uint32_t> want;
    for (std::size_t i = 0; i < keys.size(); ++i)
      want.emplace(keys[i], values[i]);
    map_t<TestType> map(policy);
    map.insert(policy, on(policy, keys), on(policy, values));
    check_find(policy, map, want, {100'000, 100'001, 1ull << 50});
  }
  SECTION("keys that all share one probe chain, with linear and double hashing") {
    auto keys = random_integers<std::uint64_t>(3000, 5, 0, 1ull << 62);
    std::vector<std::uint32_t> values(keys.size());
    std::iota(values.begin(), values.end(), 0u);
    std::unordered_map<std::uint64_t, std::uint32_t> want;
    for (std::size_t i = 0; i < keys.size(); ++i)
      want.emplace(keys[i], values[i]);
    map_t<TestType, std::uint64_t, std::uint32_t, constant_hash> linear(policy);
    linear.insert(policy, on(policy, keys), on(policy, values));
    check_find(policy, linear, want, {1, 2, 3});
    map_t<TestType, std::uint64_t, std::uint32_t, constant_hash, disc::double_hashing> dbl(policy);
    dbl.insert(policy, on(policy, keys), on(policy, values));
    check_find(policy, dbl, want, {1, 2, 3});
  }
  SECTION("32-bit keys, 64-bit values, double hashing") {
    auto keys = random_integers<std::uint32_t>(50'000, 8, 0, 1u << 20);  // many duplicates
    auto values = random_integers<std::uint64_t>(keys.size(), 9, 0, ~std::uint64_t(0) - 1);
    std::unordered_map<std::uint32_t, std::uint64_t> sums;
    for (std::size_t i = 0; i < keys.size(); ++i)
      sums[keys[i]] += values[i];
    disc::hash_map<std::uint32_t, std::uint64_t, disc::memory_space_t<TestType>, disc::murmur_hash,
                   disc::double_hashing>
        map(policy);
    map.insert_or_apply(policy, on(policy, keys), on(policy, values), disc::plus{});
    check_find(policy, map, sums, {(1u << 20) + 1});
  }
}

TEMPLATE_TEST_CASE("hash_map erase leaves tombstones that rehash drops", "[hash]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  std::vector<std::uint64_t> keys(50'000);
  std::iota(keys.begin(), keys.end(), 1000);
  std::vector<std::uint32_t> values(keys.size(), 1);
  map_t<TestType> map(policy);
  map.insert(policy, on(policy, keys), on(policy, values));
  std::vector<std::uint64_t> odd, even;
  for (auto k : keys)
    (k % 2 ? odd : even).push_back(k);
  odd.push_back(7);  // absent: ignored
  REQUIRE(map.erase(policy, on(policy, odd)) == odd.size() - 1);
  REQUIRE(map.erase(policy, on(policy, odd)) == 0);
  std::unordered_map<std::uint64_t, std::uint32_t> want;
  for (auto k : even)
    want.emplace(k, 1);
  check_find(policy, map, want, odd);
  std::size_t capacity = map.capacity();
  map.rehash(policy);
  REQUIRE(map.capacity() <= capacity);
  check_find(policy, map, want, odd);
  // Re-insert the erased keys with a new value.
  std::vector<std::uint32_t> twos(odd.size(), 2);
  REQUIRE(map.insert(policy, on(policy, odd), on(policy, twos)) == odd.size());
  for (auto k : odd)
    want.emplace(k, 2);
  check_find(policy, map, want, {3, 5});
  map.clear(policy);
  REQUIRE(map.size(policy) == 0);
  REQUIRE(content(policy, map).empty());
}

TEMPLATE_TEST_CASE("hash_map grows from capacity 1 to 10^7 keys", "[hash]", DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  map_t<TestType> map(policy, 1);
  std::size_t total = 0;
  std::uint64_t next = 0;
  for (std::size_t batch = 1; total < 10'000'000; batch *= 4) {
    batch = std::min(batch, 10'000'000 - total);
    std::vector<std::uint64_t> keys(batch);
    for (auto& k : keys)
      k = (next++) * 0x9E3779B97F4A7C15ull >> 1;  // distinct, scattered
    std::vector<std::uint32_t> values(batch);
    for (std::size_t i = 0; i < batch; ++i)
      values[i] = static_cast<std::uint32_t>(keys[i]);
    REQUIRE(map.insert(policy, on(policy, keys), on(policy, values)) == batch);
    total += batch;
    REQUIRE(map.size(policy) == total);
    REQUIRE(static_cast<double>(total) <= map.max_load_factor() * map.capacity());
  }
  // Spot-check a sample of all keys ever inserted.
  std::vector<std::uint64_t> sample;
  for (std::uint64_t i = 0; i < next; i += 997)
    sample.push_back(i * 0x9E3779B97F4A7C15ull >> 1);
  auto ds = disc::to_buffer(policy, sample);
  disc::buffer<std::uint32_t, disc::memory_space_t<TestType>> dv(policy, sample.size());
  map.find(policy, ds, dv);
  auto got = disc::to_host(policy, dv);
  for (std::size_t i = 0; i < sample.size(); ++i)
    REQUIRE(got[i] == static_cast<std::uint32_t>(sample[i]));
}

TEMPLATE_TEST_CASE("insert_or_apply matches a serial reduction for add, min, max and a functor",
                   "[hash]", DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  auto keys = random_integers<std::uint64_t>(300'000, 21, 0, 5000);
  auto values = random_integers<std::uint32_t>(keys.size(), 22, 0, 1u << 20);
  auto run = [&](auto op, auto serial) {
    std::unordered_map<std::uint64_t, std::uint32_t> want;
    for (std::size_t i = 0; i < keys.size(); ++i) {
      auto [it, fresh] = want.emplace(keys[i], values[i]);
      if (!fresh) it->second = serial(it->second, values[i]);
    }
    map_t<TestType> map(policy);
    // Two batches: the second folds into values written by the first.
    std::size_t half = keys.size() / 3;
    auto dk = disc::to_buffer(policy, keys);
    auto dv = disc::to_buffer(policy, values);
    map.insert_or_apply(policy, dk.view().first(half), dv.view().first(half), op);
    map.insert_or_apply(policy, dk.view().subview(half, keys.size() - half),
                        dv.view().subview(half, keys.size() - half), op);
    check_find(policy, map, want, {5001, 5002});
  };
  run(disc::plus{}, [](auto a, auto b) { return a + b; });
  run(disc::minimum{}, [](auto a, auto b) { return std::min(a, b); });
  run(disc::maximum{}, [](auto a, auto b) { return std::max(a, b); });
  run(bit_or{}, [](auto a, auto b) { return a | b; });

  SECTION("float sums of exactly representable values") {
    std::vector<std::uint64_t> k(100'000);
    for (std::size_t i = 0; i < k.size(); ++i)
      k[i] = i % 100;
    std::vector<float> v(k.size(), 0.25f);
    disc::hash_map<std::uint64_t, float, disc::memory_space_t<TestType>> fmap(policy);
    fmap.insert_or_apply(policy, on(policy, k), on(policy, v), disc::plus{});
    auto c = content(policy, fmap);
    REQUIRE(c.size() == 100);
    for (auto& [key, sum] : c)
      REQUIRE(sum == 250.0f);
  }
}

TEMPLATE_TEST_CASE("index mode assigns dense indices that survive growth", "[hash]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  auto keys = random_integers<std::uint64_t>(200'000, 31, 0, 60'000);
  std::unordered_set<std::uint64_t> distinct(keys.begin(), keys.end());
  map_t<TestType> map(policy, 1);
  disc::buffer<std::uint32_t, disc::memory_space_t<TestType>> idx(policy, keys.size());
  auto dk = disc::to_buffer(policy, keys);
  REQUIRE(map.insert_index(policy, dk, idx) == distinct.size());
  REQUIRE(map.index_count(policy) == distinct.size());
  auto got = disc::to_host(policy, idx);
  std::unordered_map<std::uint64_t, std::uint32_t> index_of;
  std::vector<int> used(distinct.size(), 0);
  for (std::size_t i = 0; i < keys.size(); ++i) {
    REQUIRE(got[i] < distinct.size());
    auto [it, fresh] = index_of.emplace(keys[i], got[i]);
    REQUIRE(it->second == got[i]);            // one key, one index
    if (fresh) REQUIRE(used[got[i]]++ == 0);  // one index, one key
  }
  // Grow far beyond the current capacity: old indices stay, new keys continue the sequence.
  std::vector<std::uint64_t> more(500'000);
  std::iota(more.begin(), more.end(), 100'000);
  REQUIRE(map.insert_index(policy, on(policy, more), disc::view<std::uint32_t>()) == more.size());
  std::vector<std::uint64_t> old_keys;
  for (auto& [k, i] : index_of)
    old_keys.push_back(k);
  disc::buffer<std::uint32_t, disc::memory_space_t<TestType>> now(policy, old_keys.size());
  map.find(policy, disc::to_buffer(policy, old_keys), now);
  auto now_host = disc::to_host(policy, now);
  for (std::size_t i = 0; i < old_keys.size(); ++i)
    REQUIRE(now_host[i] == index_of[old_keys[i]]);
  REQUIRE(map.size(policy) == distinct.size() + more.size());
  REQUIRE(map.index_count(policy) == distinct.size() + more.size());
}

TEMPLATE_TEST_CASE("hash_map refs insert and find inside parallel loops", "[hash]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  map_t<TestType> map(policy, 100'000);
  auto r = map.ref();
  disc::buffer<std::uint32_t, disc::memory_space_t<TestType>> found(policy, 200'000);
  auto f = found.view();
  // Every key is inserted twice by different iterations; finds run in the same loop.
  disc::for_each_index(policy, 200'000, [=] DISC_HD(std::size_t i) {
    std::uint64_t key = i % 100'000;
    r.insert(key, static_cast<std::uint32_t>(key * 3));
    f[i] = r.find(key);
  });
  REQUIRE(map.size(policy) == 100'000);
  auto got = disc::to_host(policy, found);
  for (std::size_t i = 0; i < got.size(); ++i)
    REQUIRE(got[i] == (i % 100'000) * 3);
  // A ref cannot grow: a full table reports `full`.
  map_t<TestType> tiny(policy, 1);
  auto tr = tiny.ref();
  disc::buffer<int, disc::memory_space_t<TestType>> status(policy, tr.capacity() + 1);
  auto sv = status.view();
  disc::for_each_index(policy, 1, [=] DISC_HD(std::size_t) {
    for (std::size_t k = 0; k < sv.size(); ++k)
      sv[k] = static_cast<int>(tr.insert(k, 1));
  });
  auto st = disc::to_host(policy, status);
  REQUIRE(st.back() == static_cast<int>(disc::insert_status::full));
}

TEMPLATE_TEST_CASE("hash_map rejects reserved keys and bad options without changing", "[hash]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  map_t<TestType> map(policy);
  std::vector<std::uint64_t> keys = {1, 2, 3, ~std::uint64_t(0) - 1, 5};
  std::vector<std::uint32_t> values(keys.size(), 1);
  map.insert(policy, on(policy, std::vector<std::uint64_t>{9}),
             on(policy, std::vector<std::uint32_t>{9}));
  disc_test::require_disc_error([&] { map.insert(policy, on(policy, keys), on(policy, values)); },
                                "disc::hash_map::insert: key 3 equals a reserved sentinel");
  disc_test::require_disc_error(
      [&] { map.insert_or_apply(policy, on(policy, keys), on(policy, values), disc::plus{}); },
      "insert_or_apply: key 3");
  REQUIRE(content(policy, map) == std::map<std::uint64_t, std::uint32_t>{{9, 9}});
  disc_test::require_disc_error(
      [&] { map.insert(policy, on(policy, keys), on(policy, std::vector<std::uint32_t>(2))); },
      "keys has 5 elements but values has 2");
  disc_test::require_disc_error(
      [&] {
        map_t<TestType>(policy, 0, {1.0, {}});
      },
      "max_load_factor must lie in (0, 1)");
  disc::hash_map_options<std::uint64_t, std::uint32_t> same;
  same.sentinels.erased_key = same.sentinels.empty_key;
  disc_test::require_disc_error([&] { map_t<TestType>(policy, 0, same); }, "sentinels must differ");
}

#if DISC_HAS_CUDA
TEST_CASE("host and cuda hash maps hold identical content", "[hash][cuda]") {
  auto keys = random_integers<std::uint64_t>(1'000'000, 41, 0, 300'000);
  auto values = random_integers<std::uint32_t>(keys.size(), 42, 0, 100);
  auto run = [&](const auto& policy) {
    map_t<std::remove_cvref_t<decltype(policy)>> map(policy);
    map.insert_or_apply(policy, on(policy, keys), on(policy, values), disc::plus{});
    return content(policy, map);
  };
  REQUIRE(run(disc::host{}) == run(disc::cuda{}));
}
#endif

#if DISC_HAS_CUDA
TEST_CASE("cuda calls given host memory fail with a clear error", "[hash][cuda]") {
  disc::cuda policy;
  map_t<disc::cuda> map(policy);
  std::vector<std::uint64_t> keys = {1, 2, 3};
  std::vector<std::uint32_t> values = {1, 2, 3};
  disc_test::require_disc_error(
      [&] { map.insert(policy, keys, on(policy, values)); },
      "disc::hash_map::insert: keys is in host memory, but disc::cuda calls need device memory");
  REQUIRE(map.size(policy) == 0);
  disc::hash_map<std::uint64_t, std::uint32_t, disc::host_memory> host_map(disc::host{});
  auto device_keys = on(policy, keys);
  disc_test::require_disc_error(
      [&] {
        host_map.insert(disc::host{}, device_keys.view(), disc::view<const std::uint32_t>(values));
      },
      "keys is in device memory, but disc::host calls need host memory");
}
#endif

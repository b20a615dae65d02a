// The bulk primitives against the std algorithms, on adversarial sizes, for every policy.
#include "../support/test_support.hpp"

#include <disc/core/detail/runs.hpp>
#include <disc/core/detail/sort_bits.hpp>

#include <algorithm>
#include <limits>
#include <numeric>

namespace core_primitives_test {

using disc_test::adversarial_sizes;
using disc_test::make_policy;
using disc_test::random_integers;

struct times_three {
  DISC_HD std::uint64_t operator()(std::uint64_t x) const { return 3 * x + 1; }
};
struct negate {
  DISC_HD int operator()(int x) const { return -x; }
};
struct descending {
  DISC_HD bool operator()(float a, float b) const { return a > b; }
};
struct same_half {
  DISC_HD bool operator()(std::uint64_t a, std::uint64_t b) const { return a / 2 == b / 2; }
};
struct is_odd {
  DISC_HD bool operator()(std::uint64_t x) const { return (x & 1u) != 0; }
};
/// x -> a x + b under wrap-around: composition is associative and not commutative, so a scan
/// that combines out of order gives a different result.
struct affine {
  std::uint32_t a = 1, b = 0;
  friend bool operator==(const affine&, const affine&) = default;
};
struct compose {
  DISC_HD affine operator()(const affine& f, const affine& g) const {
    return {f.a * g.a, f.b * g.a + g.b};
  }
};
struct low_bit_set {
  DISC_HD bool operator()(std::uint32_t x) const { return (x & 1u) != 0; }
};

/// The one-block path's edges (single_block.hpp: tiles of 4096, limit 16384) and both sides.
inline std::vector<std::size_t> tile_sizes() {
  return {1, 2, 511, 512, 4095, 4096, 4097, 8191, 12289, 16383, 16384, 16385, 40000};
}

}  // namespace core_primitives_test

using namespace core_primitives_test;

TEMPLATE_TEST_CASE("for_each_index, transform, fill and sequence", "[core]", DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  for (std::size_t n : adversarial_sizes()) {
    CAPTURE(n);
    disc::buffer<std::uint64_t, disc::memory_space_t<TestType>> a(policy, n), b(policy, n);
    auto av = a.view();
    disc::for_each_index(policy, n, [=] DISC_HD(std::size_t i) { av[i] = i * i; });
    disc::transform(policy, a, b, times_three{});
    auto got = disc::to_host(policy, b);
    std::vector<std::uint64_t> want(n);
    for (std::size_t i = 0; i < n; ++i)
      want[i] = 3 * i * i + 1;
    REQUIRE(got == want);

    disc::fill(policy, a, std::uint64_t{7});
    REQUIRE(disc::to_host(policy, a) == std::vector<std::uint64_t>(n, 7));
    disc::sequence(policy, a, std::uint64_t{5}, std::uint64_t{2});
    std::vector<std::uint64_t> seq(n);
    for (std::size_t i = 0; i < n; ++i)
      seq[i] = 5 + 2 * i;
    REQUIRE(disc::to_host(policy, a) == seq);
  }
}

TEMPLATE_TEST_CASE("reduce and transform_reduce match std::accumulate", "[core]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  for (std::size_t n : adversarial_sizes()) {
    CAPTURE(n);
    auto host = random_integers<std::int64_t>(n, n + 1, -(1ll << 40), 1ll << 40);
    auto dev = disc::to_buffer(policy, host);
    REQUIRE(disc::reduce(policy, dev, std::int64_t{3})
            == std::accumulate(host.begin(), host.end(), std::int64_t{3}));
    const auto lowest = std::numeric_limits<std::int64_t>::lowest();
    REQUIRE(disc::reduce(policy, dev, lowest, disc::maximum{})
            == (n == 0 ? lowest : *std::max_element(host.begin(), host.end())));
    auto sum_sq = disc::transform_reduce(
        policy, n, [] DISC_HD(std::size_t i) { return static_cast<std::uint64_t>(i * i); },
        std::uint64_t{0});
    std::uint64_t want = 0;
    for (std::size_t i = 0; i < n; ++i)
      want += i * i;
    REQUIRE(sum_sq == want);
  }
}

/// A value of a mixed layout for read_each: alignment gaps between the staged values.
struct census_value {
  std::uint8_t tag = 0;
  std::uint64_t count = 0;
  float share = 0;
  friend bool operator==(const census_value&, const census_value&) = default;
};

TEMPLATE_TEST_CASE("transform_reduce_into and read_each give what transform_reduce returns",
                   "[core]", DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  using M = disc::memory_space_t<TestType>;
  const auto square = [] DISC_HD(std::size_t i) {
    return static_cast<std::uint64_t>(i * i);
  };
  for (std::size_t n : adversarial_sizes()) {
    CAPTURE(n);
    disc::buffer<std::uint64_t, M> sum(policy, 3);
    disc::fill(policy, sum, std::uint64_t{99});
    disc::transform_reduce_into(policy, n, square, std::uint64_t{5}, disc::plus{},
                                sum.view().subview(1, 2));  // writes the first element only
    const auto host = random_integers<std::int32_t>(n + 1, n, -1000, 1000);
    const auto dev = disc::to_buffer(policy, host);
    const disc::buffer<census_value, M> mixed =
        disc::to_buffer(policy, std::vector<census_value>{{7, n, 0.5f}});
    const auto [s, first, last, c] =
        disc::read_each(policy, sum.view().subview(1, 1), dev.view().first(1),
                        dev.view().subview(n, 1), mixed.view());
    REQUIRE(s == disc::transform_reduce(policy, n, square, std::uint64_t{5}));
    REQUIRE(first == host.front());
    REQUIRE(last == host.back());
    REQUIRE(c == census_value{7, n, 0.5f});
    REQUIRE(disc::to_host(policy, sum) == std::vector<std::uint64_t>{99, s, 99});
  }
  disc::buffer<int, M> empty(policy, 0);
  REQUIRE_THROWS_WITH(disc::read_each(policy, empty.view()),
                      Catch::Contains("disc::read_each") && Catch::Contains("empty"));
  REQUIRE_THROWS_WITH(disc::transform_reduce_into(policy, 3, square, std::uint64_t{0}, disc::plus{},
                                                  disc::view<std::uint64_t>{}),
                      Catch::Contains("disc::transform_reduce_into"));
}

TEMPLATE_TEST_CASE("inclusive and exclusive scans match std", "[core]", DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  for (std::size_t n : adversarial_sizes()) {
    CAPTURE(n);
    auto host = random_integers<std::uint32_t>(n, 7 * n, 0, 1000);
    auto in = disc::to_buffer(policy, host);
    disc::buffer<std::uint32_t, disc::memory_space_t<TestType>> out(policy, n);
    std::vector<std::uint32_t> want(n);

    disc::inclusive_scan(policy, in, out);
    std::inclusive_scan(host.begin(), host.end(), want.begin());
    REQUIRE(disc::to_host(policy, out) == want);

    disc::exclusive_scan(policy, in, out, std::uint32_t{9});
    std::exclusive_scan(host.begin(), host.end(), want.begin(), std::uint32_t{9});
    REQUIRE(disc::to_host(policy, out) == want);

    disc::inclusive_scan(policy, in, in, disc::maximum{});  // in place
    std::inclusive_scan(host.begin(), host.end(), want.begin(),
                        [](auto a, auto b) { return std::max(a, b); });
    REQUIRE(disc::to_host(policy, in) == want);
  }
}

TEMPLATE_TEST_CASE("scans and selections agree with serial code across tile and limit sizes",
                   "[core]", DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  using M = disc::memory_space_t<TestType>;
  for (std::size_t n : tile_sizes()) {
    CAPTURE(n);
    const auto ints = random_integers<std::uint32_t>(n, 3 * n + 1, 0, 1u << 20);
    std::vector<affine> fs(n);
    for (std::size_t i = 0; i < n; ++i)
      fs[i] = {2 * ints[i] + 1, ints[i] >> 3};
    auto in = disc::to_buffer(policy, fs);
    disc::buffer<affine, M> out(policy, n);
    std::vector<affine> want(n);
    std::inclusive_scan(fs.begin(), fs.end(), want.begin(), compose{});
    disc::inclusive_scan(policy, in, out, compose{});
    REQUIRE(disc::to_host(policy, out) == want);
    const affine start{3, 7};
    std::exclusive_scan(fs.begin(), fs.end(), want.begin(), start, compose{});
    disc::exclusive_scan(policy, in, in, start, compose{});  // in place
    REQUIRE(disc::to_host(policy, in) == want);

    auto iv = disc::to_buffer(policy, ints);
    disc::buffer<std::uint32_t, M> kept(policy, n);
    std::vector<std::uint32_t> want_kept, want_idx;
    for (std::size_t i = 0; i < n; ++i)
      if (ints[i] & 1u) {
        want_kept.push_back(ints[i]);
        want_idx.push_back(static_cast<std::uint32_t>(i));
      }
    std::size_t m = disc::copy_if(policy, iv, kept, low_bit_set{});
    REQUIRE(m == want_kept.size());
    REQUIRE(disc::to_host(policy, kept.view().first(m)) == want_kept);
    std::vector<std::uint32_t> idx(n);
    std::iota(idx.begin(), idx.end(), 0u);
    auto ids = disc::to_buffer(policy, idx);
    m = disc::copy_if(policy, ids, iv, kept, low_bit_set{});  // stencil form
    REQUIRE(m == want_idx.size());
    REQUIRE(disc::to_host(policy, kept.view().first(m)) == want_idx);
    // Nothing kept and everything kept.
    REQUIRE(disc::copy_if(policy, ids, kept, [] DISC_HD(std::uint32_t) { return false; }) == 0);
    REQUIRE(disc::copy_if(policy, ids, kept, [] DISC_HD(std::uint32_t) { return true; }) == n);
    REQUIRE(disc::to_host(policy, kept) == idx);
  }
}

TEMPLATE_TEST_CASE("sort and stable sort_by_key match std::stable_sort", "[core]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  auto sizes = adversarial_sizes();
  sizes.push_back(10'000'000);
  for (std::size_t n : sizes) {
    CAPTURE(n);
    // Few distinct keys, so stability is exercised; the range's extremes are always present.
    auto keys = random_integers<std::uint64_t>(n, n, 0, n / 8 + 1);
    if (n > 2) {
      keys[0] = std::numeric_limits<std::uint64_t>::max();
      keys[n / 2] = 0;
    }
    std::vector<std::uint32_t> values(n);
    std::iota(values.begin(), values.end(), 0u);
    auto k = disc::to_buffer(policy, keys);
    auto v = disc::to_buffer(policy, values);
    disc::sort_by_key(policy, k, v);

    std::vector<std::pair<std::uint64_t, std::uint32_t>> pairs(n);
    for (std::size_t i = 0; i < n; ++i)
      pairs[i] = {keys[i], values[i]};
    std::stable_sort(pairs.begin(), pairs.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    auto got_k = disc::to_host(policy, k);
    auto got_v = disc::to_host(policy, v);
    for (std::size_t i = 0; i < n; ++i) {
      if (got_k[i] != pairs[i].first || got_v[i] != pairs[i].second) {
        FAIL("mismatch at " << i);
      }
    }

    auto k2 = disc::to_buffer(policy, keys);
    disc::sort(policy, k2);
    std::sort(keys.begin(), keys.end());
    REQUIRE(disc::to_host(policy, k2) == keys);
  }
}

TEMPLATE_TEST_CASE("low-bit radix sorts match std::stable_sort on keys that fit", "[core]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  // Widths at, below and across the 8-bit digits (an odd pass count leaves CUB's result in the
  // alternate buffer), up to the full key; keys span [0, 2^bits) with both ends present.
  for (int bits : {1, 7, 8, 9, 17, 24, 33, 44, 63, 64}) {
    for (std::size_t n : adversarial_sizes()) {
      CAPTURE(bits, n);
      const std::uint64_t top = bits == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << bits) - 1;
      // Few distinct keys when n is large, so stability is exercised.
      auto keys = random_integers<std::uint64_t>(n, 31 * n + bits, 0, std::min(top, n / 4 + 1));
      if (n > 2) {
        keys[0] = top;
        keys[n / 2] = 0;
      }
      REQUIRE(disc::detail::key_bits_for(top) == bits);
      std::vector<std::uint32_t> values(n);
      std::iota(values.begin(), values.end(), 0u);
      auto k = disc::to_buffer(policy, keys);
      auto v = disc::to_buffer(policy, values);
      disc::detail::sort_by_key_bits(policy, k, v, bits);
      std::vector<std::uint32_t> want(n);
      std::iota(want.begin(), want.end(), 0u);
      std::stable_sort(want.begin(), want.end(),
                       [&](std::uint32_t a, std::uint32_t b) { return keys[a] < keys[b]; });
      REQUIRE(disc::to_host(policy, v) == want);
      auto sorted = keys;
      std::sort(sorted.begin(), sorted.end());
      REQUIRE(disc::to_host(policy, k) == sorted);

      // 32-bit keys only (keys of up to 32 bits, the low half of wider ones).
      const int small_bits = std::min(bits, 32);
      const std::uint32_t mask = small_bits == 32 ? ~0u : (1u << small_bits) - 1;
      std::vector<std::uint32_t> small(n);
      for (std::size_t i = 0; i < n; ++i)
        small[i] = static_cast<std::uint32_t>(keys[i]) & mask;
      auto s = disc::to_buffer(policy, small);
      disc::detail::sort_bits(policy, s, small_bits);
      std::sort(small.begin(), small.end());
      REQUIRE(disc::to_host(policy, s) == small);
    }
  }
}

TEMPLATE_TEST_CASE("sort orders floats with infinities and a custom comparator", "[core]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<float> host = {3.5f, -inf, 0.0f, inf, -1e-30f, 1e30f, -2.0f, 3.5f, 1e-45f};
  auto dev = disc::to_buffer(policy, host);
  disc::sort(policy, dev);
  auto want = host;
  std::sort(want.begin(), want.end());
  REQUIRE(disc::to_host(policy, dev) == want);

  disc::sort(policy, dev, descending{});
  std::sort(want.begin(), want.end(), std::greater<>{});
  REQUIRE(disc::to_host(policy, dev) == want);
}

TEMPLATE_TEST_CASE("reduce_by_key, unique and unique_by_key match serial code", "[core]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  for (std::size_t n : adversarial_sizes()) {
    CAPTURE(n);
    auto keys = random_integers<std::uint64_t>(n, 3 * n + 1, 0, 5);
    std::sort(keys.begin(), keys.end());  // long runs, and some keys absent
    auto values = random_integers<std::int32_t>(n, n, -100, 100);
    std::vector<std::uint64_t> want_k;
    std::vector<std::int32_t> want_v;
    for (std::size_t i = 0; i < n; ++i) {
      if (i == 0 || keys[i] != keys[i - 1]) {
        want_k.push_back(keys[i]);
        want_v.push_back(0);
      }
      want_v.back() += values[i];
    }
    auto k = disc::to_buffer(policy, keys);
    auto v = disc::to_buffer(policy, values);
    disc::buffer<std::uint64_t, disc::memory_space_t<TestType>> ko(policy, n);
    disc::buffer<std::int32_t, disc::memory_space_t<TestType>> vo(policy, n);
    std::size_t runs = disc::reduce_by_key(policy, k, v, ko, vo);
    REQUIRE(runs == want_k.size());
    auto got_k = disc::to_host(policy, ko);
    auto got_v = disc::to_host(policy, vo);
    got_k.resize(runs);
    got_v.resize(runs);
    REQUIRE(got_k == want_k);
    REQUIRE(got_v == want_v);

    // unique_by_key keeps the first value of each run.
    std::vector<std::int32_t> first_v;
    for (std::size_t i = 0; i < n; ++i)
      if (i == 0 || keys[i] != keys[i - 1]) first_v.push_back(values[i]);
    std::size_t m = disc::unique_by_key(policy, k, v);
    REQUIRE(m == want_k.size());
    auto uk = disc::to_host(policy, k);
    auto uv = disc::to_host(policy, v);
    REQUIRE(std::vector<std::uint64_t>(uk.begin(), uk.begin() + m) == want_k);
    REQUIRE(std::vector<std::int32_t>(uv.begin(), uv.begin() + m) == first_v);

    auto k2 = disc::to_buffer(policy, keys);
    REQUIRE(disc::unique(policy, k2) == want_k.size());
    auto got_u = disc::to_host(policy, k2);
    REQUIRE(std::vector<std::uint64_t>(got_u.begin(), got_u.begin() + m) == want_k);

    // Unsorted data: only consecutive repeats go (CUB on CUDA for ==, Thrust for a custom
    // equality), with the extremes present.
    auto raw = random_integers<std::uint64_t>(n, 7 * n + 3, 0, 3);
    if (n > 3) raw[1] = raw[2] = std::numeric_limits<std::uint64_t>::max();
    std::vector<std::uint64_t> want_u, want_half;
    for (std::size_t i = 0; i < n; ++i) {
      if (i == 0 || raw[i] != raw[i - 1]) want_u.push_back(raw[i]);
      if (i == 0 || raw[i] / 2 != raw[i - 1] / 2) want_half.push_back(raw[i]);
    }
    auto r = disc::to_buffer(policy, raw);
    const std::size_t ru = disc::unique(policy, r);
    auto got_r = disc::to_host(policy, r);
    REQUIRE(std::vector<std::uint64_t>(got_r.begin(), got_r.begin() + ru) == want_u);
    auto h = disc::to_buffer(policy, raw);
    const std::size_t hu = disc::unique(policy, h, same_half{});
    auto got_h = disc::to_host(policy, h);
    REQUIRE(std::vector<std::uint64_t>(got_h.begin(), got_h.begin() + hu) == want_half);
    // reduce_by_key with the custom equality: runs of equal halves. Which key of a run is
    // written is unspecified (Thrust on CUDA writes another than the host), so keys compare
    // by half.
    std::vector<std::uint64_t> want_hk;
    std::vector<std::int32_t> want_hv;
    for (std::size_t i = 0; i < n; ++i) {
      if (i == 0 || raw[i] / 2 != raw[i - 1] / 2) {
        want_hk.push_back(raw[i]);
        want_hv.push_back(0);
      }
      want_hv.back() += values[i];
    }
    auto rk = disc::to_buffer(policy, raw);
    auto rv = disc::to_buffer(policy, values);
    runs = disc::reduce_by_key(policy, rk, rv, ko, vo, disc::plus{}, same_half{});
    REQUIRE(runs == want_hk.size());
    got_k = disc::to_host(policy, ko);
    got_v = disc::to_host(policy, vo);
    for (std::size_t i = 0; i < runs; ++i)
      REQUIRE(got_k[i] / 2 == want_hk[i] / 2);
    REQUIRE(std::vector<std::int32_t>(got_v.begin(), got_v.begin() + runs) == want_hv);
  }
}

TEMPLATE_TEST_CASE("unique_sorted and run_offsets find the runs of sorted data", "[core]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  using M = disc::memory_space_t<TestType>;
  for (std::size_t n : adversarial_sizes()) {
    CAPTURE(n);
    auto host = random_integers<std::uint32_t>(n, 3 * n + 1, 0, 1 + std::uint32_t(n / 4));
    std::sort(host.begin(), host.end());  // few distinct values: long runs
    const disc::buffer<std::uint32_t, M> data = disc::to_buffer(policy, host);
    std::vector<std::uint32_t> want = host, starts;
    want.erase(std::unique(want.begin(), want.end()), want.end());
    REQUIRE(disc::to_host(policy, disc::detail::unique_sorted(policy, data)) == want);
    for (std::size_t i = 0; i < n; ++i)
      if (i == 0 || host[i] != host[i - 1]) starts.push_back(std::uint32_t(i));
    starts.push_back(std::uint32_t(n));
    disc::buffer<std::uint32_t, M> got(policy, n + 1);
    const std::size_t runs = disc::detail::run_offsets(
        policy, n, disc::is_run_head<std::uint32_t>{data.view()}, got.view());
    REQUIRE(runs + 1 == starts.size());
    const auto h = disc::to_host(policy, got);
    REQUIRE(std::vector<std::uint32_t>(h.begin(), h.begin() + std::ptrdiff_t(runs + 1)) == starts);
  }
}

TEMPLATE_TEST_CASE("copy_if, select_indices and count_if keep order", "[core]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  for (std::size_t n : adversarial_sizes()) {
    CAPTURE(n);
    auto host = random_integers<std::uint64_t>(n, n + 5, 0, 1u << 30);
    auto in = disc::to_buffer(policy, host);
    disc::buffer<std::uint64_t, disc::memory_space_t<TestType>> out(policy, n);
    std::vector<std::uint64_t> want;
    std::copy_if(host.begin(), host.end(), std::back_inserter(want), is_odd{});
    std::size_t m = disc::copy_if(policy, in, out, is_odd{});
    REQUIRE(m == want.size());
    auto got = disc::to_host(policy, out);
    REQUIRE(std::vector<std::uint64_t>(got.begin(), got.begin() + m) == want);
    REQUIRE(disc::count_if(policy, in, is_odd{}) == want.size());

    // Stencil form: keep in[i] where stencil[i] is odd, with in = 0..n-1.
    std::vector<std::uint64_t> idx(n);
    std::iota(idx.begin(), idx.end(), 0);
    auto iv = disc::to_buffer(policy, idx);
    m = disc::copy_if(policy, iv, in, out, is_odd{});
    std::vector<std::uint64_t> want_idx;
    for (std::size_t i = 0; i < n; ++i)
      if (host[i] & 1u) want_idx.push_back(i);
    REQUIRE(m == want_idx.size());
    got = disc::to_host(policy, out);
    REQUIRE(std::vector<std::uint64_t>(got.begin(), got.begin() + m) == want_idx);

    disc::buffer<std::uint32_t, disc::memory_space_t<TestType>> sel(policy, n);
    auto inv = in.view();
    m = disc::select_indices(policy, n, sel,
                             [=] DISC_HD(std::uint32_t i) { return (inv[i] & 1u) != 0; });
    REQUIRE(m == want_idx.size());
    auto got_sel = disc::to_host(policy, sel);
    for (std::size_t i = 0; i < m; ++i)
      REQUIRE(got_sel[i] == want_idx[i]);

    // The count left in device memory, read later: the same selection.
    disc::buffer<std::uint32_t, disc::memory_space_t<TestType>> later(policy, n);
    disc::buffer<std::int64_t, disc::memory_space_t<TestType>> count(policy, 1);
    disc::fill(policy, count, std::int64_t{-7});
    disc::detail::select_indices_into(
        policy, n, later, [=] DISC_HD(std::uint32_t i) { return (inv[i] & 1u) != 0; },
        count.view());
    const auto [c] = disc::read_each(policy, count.view());
    REQUIRE(c == static_cast<std::int64_t>(want_idx.size()));
    const auto got_later = disc::to_host(policy, later);
    for (std::size_t i = 0; i < want_idx.size(); ++i)
      REQUIRE(got_later[i] == want_idx[i]);
  }
}

TEMPLATE_TEST_CASE("gather, scatter and binary searches match serial code", "[core]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  for (std::size_t n : adversarial_sizes()) {
    CAPTURE(n);
    std::vector<std::uint32_t> perm(n);
    std::iota(perm.begin(), perm.end(), 0u);
    std::shuffle(perm.begin(), perm.end(), std::mt19937_64(n));
    auto data = random_integers<std::int64_t>(n, n * 11, -5, 5);
    auto p = disc::to_buffer(policy, perm);
    auto d = disc::to_buffer(policy, data);
    disc::buffer<std::int64_t, disc::memory_space_t<TestType>> out(policy, n);

    disc::gather(policy, p, d, out);
    auto got = disc::to_host(policy, out);
    for (std::size_t i = 0; i < n; ++i)
      REQUIRE(got[i] == data[perm[i]]);
    disc::scatter(policy, d, p, out);
    got = disc::to_host(policy, out);
    for (std::size_t i = 0; i < n; ++i)
      REQUIRE(got[perm[i]] == data[i]);

    std::sort(data.begin(), data.end());
    auto sorted = disc::to_buffer(policy, data);
    std::vector<std::int64_t> queries = {-6, -5, 0, 3, 5, 6};
    auto q = disc::to_buffer(policy, queries);
    disc::buffer<std::size_t, disc::memory_space_t<TestType>> pos(policy, queries.size());
    disc::lower_bound(policy, sorted, q, pos);
    auto lb = disc::to_host(policy, pos);
    disc::upper_bound(policy, sorted, q, pos);
    auto ub = disc::to_host(policy, pos);
    for (std::size_t i = 0; i < queries.size(); ++i) {
      REQUIRE(
          lb[i]
          == std::size_t(std::lower_bound(data.begin(), data.end(), queries[i]) - data.begin()));
      REQUIRE(
          ub[i]
          == std::size_t(std::upper_bound(data.begin(), data.end(), queries[i]) - data.begin()));
    }
  }
}

TEMPLATE_TEST_CASE("primitives reject mismatched sizes with a disc::error", "[core]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  disc::buffer<int, disc::memory_space_t<TestType>> a(policy, 4), b(policy, 3);
  disc_test::require_disc_error([&] { disc::transform(policy, a, b, negate{}); },
                                "disc::transform: in has 4 elements but out has 3");
  disc_test::require_disc_error([&] { disc::sort_by_key(policy, a, b); }, "disc::sort_by_key");
  disc_test::require_disc_error([&] { disc::copy_if(policy, a, b, is_odd{}); },
                                "out holds 3 elements but the call may write 4");
  disc_test::require_disc_error([&] { disc::reduce_by_key(policy, a, a, b, a); },
                                "disc::reduce_by_key: keys_out");
}

// disc's atomics under real contention, against serial results.
#include "../support/test_support.hpp"

#include <algorithm>
#include <limits>

TEMPLATE_TEST_CASE("atomic add, min, max and cas agree with a serial reduction", "[core]",
                   DISC_TEST_POLICIES) {
  auto policy = disc_test::make_policy<TestType>();
  const std::size_t n = 1 << 20;
  auto values = disc_test::random_integers<std::int64_t>(n, 77, -(1ll << 50), 1ll << 50);
  auto in = disc::to_buffer(policy, values);
  // slots: sum, min, max, the winner of a CAS race on a zero slot, the CAS zero slot itself
  std::vector<std::int64_t> init = {0, std::numeric_limits<std::int64_t>::max(),
                                    std::numeric_limits<std::int64_t>::lowest(), -1, 0};
  auto acc = disc::to_buffer(policy, init);
  auto iv = in.view();
  auto av = acc.view();
  disc::for_each_index(policy, n, [=] DISC_HD(std::size_t i) {
    disc::atomic_fetch_add(av[0], iv[i] >> 20);
    disc::atomic_fetch_min(av[1], iv[i]);
    disc::atomic_fetch_max(av[2], iv[i]);
    if (disc::atomic_cas(av[4], std::int64_t{0}, std::int64_t{1}) == 0) {
      disc::atomic_store(av[3], static_cast<std::int64_t>(i));
    }
  });
  auto got = disc::to_host(policy, acc);
  std::int64_t sum = 0;
  for (auto v : values)
    sum += v >> 20;
  REQUIRE(got[0] == sum);
  REQUIRE(got[1] == *std::min_element(values.begin(), values.end()));
  REQUIRE(got[2] == *std::max_element(values.begin(), values.end()));
  REQUIRE(got[3] >= 0);  // exactly one thread won the CAS and recorded itself
  REQUIRE(got[3] < static_cast<std::int64_t>(n));
  REQUIRE(got[4] == 1);
}

TEMPLATE_TEST_CASE("atomic float add accumulates exactly representable values", "[core]",
                   DISC_TEST_POLICIES) {
  auto policy = disc_test::make_policy<TestType>();
  std::vector<float> acc_host = {0.0f};
  auto acc = disc::to_buffer(policy, acc_host);
  auto av = acc.view();
  disc::for_each_index(policy, 1 << 16, [=] DISC_HD(std::size_t) {
    disc::atomic_fetch_add(av[0], 0.5f);  // sums stay exact in float up to 2^24
  });
  REQUIRE(disc::to_host(policy, acc)[0] == 32768.0f);
}

TEMPLATE_TEST_CASE("combined atomics agree with serial sums, minima and maxima", "[core]",
                   DISC_TEST_POLICIES) {
  auto policy = disc_test::make_policy<TestType>();
  const std::size_t n = (1 << 18) + 77;  // a partial last warp and block
  const auto values = disc_test::random_integers<std::int32_t>(n, 91, -1000, 1000);
  auto in = disc::to_buffer(policy, values);
  // Targets: all to one slot, a warp's run to one (i / 32), alternating (i % 3), random, and
  // threads that skip the call (divergent lanes): every grouping of lanes a warp can form.
  constexpr std::size_t slots = 1 + 8200 + 3 + 64;
  const auto random_slot = disc_test::random_integers<std::uint32_t>(n, 92, 0, 63);
  auto rs = disc::to_buffer(policy, random_slot);
  std::vector<std::int64_t> sum(slots, 0);
  std::vector<std::int32_t> lo(slots, std::numeric_limits<std::int32_t>::max()),
      hi(slots, std::numeric_limits<std::int32_t>::lowest());
  auto target = [](std::size_t i, std::uint32_t r, int kind) -> std::size_t {
    switch (kind) {
      case 0:
        return 0;
      case 1:
        return 1 + i / 32;
      case 2:
        return 8201 + i % 3;
      default:
        return 8204 + r;
    }
  };
  for (std::size_t i = 0; i < n; ++i)
    for (int kind = 0; kind < 4; ++kind) {
      if (kind == 3 && values[i] % 5 == 0) continue;
      const std::size_t t = target(i, random_slot[i], kind);
      sum[t] += values[i];
      lo[t] = std::min(lo[t], values[i]);
      hi[t] = std::max(hi[t], values[i]);
    }
  auto s = disc::to_buffer(policy, std::vector<std::int64_t>(slots, 0));
  auto l = disc::to_buffer(
      policy, std::vector<std::int32_t>(slots, std::numeric_limits<std::int32_t>::max()));
  auto h = disc::to_buffer(
      policy, std::vector<std::int32_t>(slots, std::numeric_limits<std::int32_t>::lowest()));
  auto iv = in.view();
  auto rv = rs.view();
  auto sv = s.view();
  auto lv = l.view();
  auto hv = h.view();
  disc::for_each_index(policy, n, [=] DISC_HD(std::size_t i) {
    for (int kind = 0; kind < 4; ++kind) {
      if (kind == 3 && iv[i] % 5 == 0) continue;
      const std::size_t t = kind == 0   ? 0
                            : kind == 1 ? 1 + i / 32
                            : kind == 2 ? 8201 + i % 3
                                        : 8204 + rv[i];
      disc::atomic_add_combined(sv[t], std::int64_t{iv[i]});
      disc::atomic_min_combined(lv[t], iv[i]);
      disc::atomic_max_combined(hv[t], iv[i]);
    }
  });
  REQUIRE(disc::to_host(policy, s) == sum);
  REQUIRE(disc::to_host(policy, l) == lo);
  REQUIRE(disc::to_host(policy, h) == hi);
}

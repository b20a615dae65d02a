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

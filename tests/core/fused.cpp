// for_each_indices: several loops in one launch against the same loops run serially, over every
// mix of adversarial sizes (empty loops beside full ones, a loop of one element, sizes that are
// not multiples of the block), and the loop builders' size checks.
#include "../support/test_support.hpp"

#include <disc/core/fused.hpp>

#include <numeric>

namespace core_fused_test {

using disc_test::adversarial_sizes;
using disc_test::make_policy;
using disc_test::random_integers;

/// out[i] = 3 * i + salt: a loop whose result names its own index.
struct write_affine {
  disc::view<std::uint64_t> out;
  std::uint64_t salt;
  DISC_HD void operator()(std::size_t i) const { out[i] = 3 * i + salt; }
};

}  // namespace core_fused_test

using namespace core_fused_test;

TEMPLATE_TEST_CASE("for_each_indices runs every loop of one launch exactly once", "[core]",
                   DISC_TEST_POLICIES) {
  using M = disc::memory_space_t<TestType>;
  auto policy = make_policy<TestType>();
  const auto sizes = adversarial_sizes();
  for (std::size_t a : sizes) {
    for (std::size_t b : {std::size_t{0}, std::size_t{1}, std::size_t{257}, a / 3}) {
      CAPTURE(a, b);
      const auto in_host = random_integers<std::uint32_t>(b + 7, a + b, 0, 1u << 30);
      auto map_host =
          random_integers<std::uint32_t>(b, 3 * a + b, 0, static_cast<std::uint32_t>(b + 6));
      auto in = disc::to_buffer(policy, in_host);
      auto map = disc::to_buffer(policy, map_host);
      disc::buffer<std::uint64_t, M> x(policy, a), s(policy, b);
      disc::buffer<std::uint32_t, M> g(policy, b), f(policy, a), c(policy, b + 7);
      // An atomic count per element would pass a loop that ran an index twice only if it also
      // missed one; the counters below catch both.
      disc::buffer<std::uint32_t, M> hits(policy, a);
      disc::fill(policy, hits, 0u);
      auto hv = hits.view();
      disc::for_each_indices(
          policy, disc::index_loop{a, write_affine{x.view(), 11}}, disc::gather_loop(map, in, g),
          disc::fill_loop(f, 9u), disc::sequence_loop(s, std::uint64_t{4}, std::uint64_t{5}),
          disc::copy_loop(in, c), disc::index_loop{a, [=] DISC_HD(std::size_t i) {
                                                     disc::atomic_fetch_add(hv[i], 1u);
                                                   }});
      std::vector<std::uint64_t> want_x(a), want_s(b);
      for (std::size_t i = 0; i < a; ++i)
        want_x[i] = 3 * i + 11;
      for (std::size_t i = 0; i < b; ++i)
        want_s[i] = 4 + 5 * i;
      std::vector<std::uint32_t> want_g(b);
      for (std::size_t i = 0; i < b; ++i)
        want_g[i] = in_host[map_host[i]];
      REQUIRE(disc::to_host(policy, x) == want_x);
      REQUIRE(disc::to_host(policy, g) == want_g);
      REQUIRE(disc::to_host(policy, f) == std::vector<std::uint32_t>(a, 9u));
      REQUIRE(disc::to_host(policy, s) == want_s);
      REQUIRE(disc::to_host(policy, c) == in_host);
      REQUIRE(disc::to_host(policy, hits) == std::vector<std::uint32_t>(a, 1u));
    }
  }
}

TEMPLATE_TEST_CASE("for_each_indices of empty loops does nothing", "[core]", DISC_TEST_POLICIES) {
  using M = disc::memory_space_t<TestType>;
  auto policy = make_policy<TestType>();
  disc::buffer<std::uint32_t, M> none(policy, 0);
  disc::for_each_indices(policy, disc::fill_loop(none, 1u), disc::copy_loop(none, none));
  disc::buffer<std::uint32_t, M> one(policy, 1);
  disc::fill(policy, one, 3u);
  disc::for_each_indices(policy, disc::fill_loop(none, 1u), disc::fill_loop(one, 8u));
  REQUIRE(disc::to_host(policy, one) == std::vector<std::uint32_t>{8u});
}

TEMPLATE_TEST_CASE("loop builders reject mismatched sizes with a disc::error", "[core]",
                   DISC_TEST_POLICIES) {
  using M = disc::memory_space_t<TestType>;
  auto policy = make_policy<TestType>();
  disc::buffer<std::uint32_t, M> three(policy, 3), four(policy, 4);
  REQUIRE_THROWS_AS(disc::gather_loop(three, four, four), disc::error);
  REQUIRE_THROWS_AS(disc::copy_loop(three, four), disc::error);
  REQUIRE_THROWS_WITH(disc::copy_loop(three, four), Catch::Contains("disc::copy_loop"));
}

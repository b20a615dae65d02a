// Binary searches over sorted views (core/detail/sorted_search.hpp) against std::lower_bound, in
// host loops and in kernels.
#include "../support/test_support.hpp"

#include <disc/core/detail/sorted_search.hpp>

#include <algorithm>
#include <cstdint>
#include <vector>

namespace core_sorted_search_test {

/// Query q's two searches: lower_bound_pair of (a[q], b[q]) and lower_bound_index of each.
struct search_pair {
  disc::view<const std::uint32_t> sorted, a, b;
  disc::view<std::uint64_t> pair, single;
  DISC_HD void operator()(std::size_t q) const {
    std::size_t ia = 0, ib = 0;
    disc::detail::lower_bound_pair(sorted, a[q], b[q], ia, ib);
    pair[2 * q] = ia;
    pair[2 * q + 1] = ib;
    single[2 * q] = disc::detail::lower_bound_index(sorted, a[q]);
    single[2 * q + 1] = disc::detail::lower_bound_index(sorted, b[q]);
  }
};

}  // namespace core_sorted_search_test

TEMPLATE_TEST_CASE("lower_bound_pair and lower_bound_index equal std::lower_bound", "[core]",
                   DISC_TEST_POLICIES) {
  using core_sorted_search_test::search_pair;
  auto policy = disc_test::make_policy<TestType>();
  for (std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{2}, std::size_t{7},
                        std::size_t{1000}, std::size_t{65537}}) {
    CAPTURE(n);
    // Few distinct values for duplicates, and both ends of the range present.
    auto sorted = disc_test::random_integers<std::uint32_t>(n, 3 * n + 1, 0, 0xffffffffu);
    for (std::size_t i = 0; i < n; ++i)
      if (i % 3 == 0) sorted[i] = sorted[i] % 64;
    if (n > 1) {
      sorted[0] = 0;
      sorted[1] = 0xffffffffu;
    }
    std::sort(sorted.begin(), sorted.end());
    const std::size_t m = 4096;
    auto a = disc_test::random_integers<std::uint32_t>(m, 5 * n + 2, 0, 0xffffffffu);
    auto b = disc_test::random_integers<std::uint32_t>(m, 7 * n + 3, 0, 0xffffffffu);
    for (std::size_t q = 0; q < m; ++q) {
      if (n > 0 && q % 4 == 0) a[q] = sorted[q % n];  // present values, duplicates included
      if (q % 5 == 0) b[q] = q % 2 ? 0u : 0xffffffffu;
    }
    std::vector<std::uint64_t> want(2 * m);
    for (std::size_t q = 0; q < m; ++q) {
      want[2 * q] = static_cast<std::uint64_t>(std::lower_bound(sorted.begin(), sorted.end(), a[q])
                                               - sorted.begin());
      want[2 * q + 1] = static_cast<std::uint64_t>(
          std::lower_bound(sorted.begin(), sorted.end(), b[q]) - sorted.begin());
    }
    const auto s_dev = disc::to_buffer(policy, sorted), a_dev = disc::to_buffer(policy, a),
               b_dev = disc::to_buffer(policy, b);
    disc::buffer<std::uint64_t, disc::memory_space_t<TestType>> pair(policy, 2 * m),
        single(policy, 2 * m);
    disc::for_each_index(
        policy, m,
        search_pair{s_dev.view(), a_dev.view(), b_dev.view(), pair.view(), single.view()});
    REQUIRE(disc::to_host(policy, pair) == want);
    REQUIRE(disc::to_host(policy, single) == want);
  }
}

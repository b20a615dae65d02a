// The segmented reductions (reduce_segments, reduce_rows, reduce_spans) and the compactions
// and offsets of a known count (select_indices_known, range_offsets_known) against loops on the
// host, on integer values so that every backend's order of reduction gives the same result:
// empty, single and very long segments, overlapping spans, and an operation with two parts.
#include "../support/test_support.hpp"

#include <disc/core/detail/csr.hpp>
#include <disc/core/detail/segmented_reduce.hpp>

#include <algorithm>

namespace core_segmented_test {

using disc_test::adversarial_sizes;
using disc_test::make_policy;
using disc_test::random_integers;

/// A sum and a maximum reduced together; {0, 0} is the identity.
struct sum_max {
  std::uint64_t sum = 0;
  std::uint32_t max = 0;
  bool operator==(const sum_max&) const = default;
};
struct sum_max_op {
  DISC_HD sum_max operator()(const sum_max& a, const sum_max& b) const {
    return {a.sum + b.sum, a.max > b.max ? a.max : b.max};
  }
};
struct value_at {
  disc::view<const std::uint32_t> values;
  DISC_HD sum_max operator()(std::size_t i) const { return {values[i], values[i]}; }
};
struct multiple_of {
  std::uint32_t k;
  DISC_HD bool operator()(std::uint32_t i) const { return i % k == 0; }
};
struct size_at {
  disc::view<const std::uint32_t> sizes;
  DISC_HD std::uint32_t operator()(std::size_t r) const { return sizes[r]; }
};

/// The reduction of values over [b, e) on the host.
inline sum_max brute(const std::vector<std::uint32_t>& values, std::size_t b, std::size_t e) {
  sum_max r;
  for (std::size_t i = b; i < e; ++i)
    r = sum_max_op{}(r, {values[i], values[i]});
  return r;
}

/// Segment sizes with empty runs, singles and one segment that holds most of the elements.
inline std::vector<std::uint32_t> segment_sizes(std::size_t segments, std::uint64_t seed) {
  auto sizes = random_integers<std::uint32_t>(segments, seed, 0, 40);
  for (std::size_t s = 0; s < segments; s += 3)
    sizes[s] = 0;
  if (segments > 1) sizes[1] = 1;
  if (segments > 4) sizes[segments / 2] = 200000;
  return sizes;
}

}  // namespace core_segmented_test

using namespace core_segmented_test;

TEMPLATE_TEST_CASE("reduce_segments and reduce_spans match a loop per segment", "[core]",
                   DISC_TEST_POLICIES) {
  using M = disc::memory_space_t<TestType>;
  auto policy = make_policy<TestType>();
  for (std::size_t segments :
       {std::size_t{0}, std::size_t{1}, std::size_t{2}, std::size_t{7}, std::size_t{1000}}) {
    CAPTURE(segments);
    const auto sizes = segment_sizes(segments, 17 + segments);
    std::vector<std::uint32_t> offsets(segments + 1, 0);
    for (std::size_t s = 0; s < segments; ++s)
      offsets[s + 1] = offsets[s] + sizes[s];
    const auto values = random_integers<std::uint32_t>(offsets.back(), 5 + segments, 0, ~0u);
    const auto dv = disc::to_buffer(policy, values);
    const auto doff = disc::to_buffer(policy, offsets);
    disc::buffer<sum_max, M> out(policy, segments);
    disc::detail::reduce_segments(policy, doff.view(), value_at{dv.view()}, out.view(), sum_max{},
                                  sum_max_op{});
    const auto got = disc::to_host(policy, out);
    for (std::size_t s = 0; s < segments; ++s)
      REQUIRE(got[s] == brute(values, offsets[s], offsets[s + 1]));

    // Spans: each segment's span shifted back by up to 5 elements and cut short by up to 3, so
    // spans overlap, leave gaps and some are empty.
    const auto shift = random_integers<std::uint32_t>(segments, 9 + segments, 0, 5);
    const auto cut = random_integers<std::uint32_t>(segments, 11 + segments, 0, 3);
    std::vector<std::uint32_t> first(segments), count(segments);
    for (std::size_t s = 0; s < segments; ++s) {
      first[s] = offsets[s] - std::min(offsets[s], shift[s]);
      count[s] = offsets[s + 1] - first[s] - std::min(offsets[s + 1] - first[s], cut[s]);
    }
    const auto dfirst = disc::to_buffer(policy, first), dcount = disc::to_buffer(policy, count);
    disc::detail::reduce_spans(policy, dfirst.view(), dcount.view(), value_at{dv.view()},
                               out.view(), sum_max{}, sum_max_op{});
    const auto spans = disc::to_host(policy, out);
    for (std::size_t s = 0; s < segments; ++s)
      REQUIRE(spans[s] == brute(values, first[s], first[s] + count[s]));
  }
}

TEMPLATE_TEST_CASE("reduce_rows matches a loop per row", "[core]", DISC_TEST_POLICIES) {
  using M = disc::memory_space_t<TestType>;
  auto policy = make_policy<TestType>();
  for (std::size_t rows : {std::size_t{0}, std::size_t{1}, std::size_t{3}, std::size_t{1025}}) {
    for (std::size_t cols : {std::size_t{0}, std::size_t{1}, std::size_t{384}, std::size_t{4097}}) {
      CAPTURE(rows, cols);
      const auto values = random_integers<std::uint32_t>(rows * cols, rows + 3 * cols, 0, ~0u);
      const auto dv = disc::to_buffer(policy, values);
      disc::buffer<sum_max, M> out(policy, rows);
      disc::fill(policy, out, sum_max{1, 1});  // a row of no columns must come back empty
      disc::detail::reduce_rows(policy, cols, value_at{dv.view()}, out.view(), sum_max{},
                                sum_max_op{});
      const auto got = disc::to_host(policy, out);
      for (std::size_t r = 0; r < rows; ++r)
        REQUIRE(got[r] == brute(values, r * cols, (r + 1) * cols));
    }
  }
}

TEMPLATE_TEST_CASE("select_indices_known and range_offsets_known match their counting forms",
                   "[core]", DISC_TEST_POLICIES) {
  using M = disc::memory_space_t<TestType>;
  auto policy = make_policy<TestType>();
  for (std::size_t n : adversarial_sizes()) {
    for (std::uint32_t k : {1u, 3u, 1000000u}) {
      CAPTURE(n, k);
      const std::size_t count = n == 0 ? 0 : (n - 1) / k + 1;
      disc::buffer<std::uint32_t, M> want(policy, n), got(policy, count);
      REQUIRE(disc::select_indices(policy, n, want, multiple_of{k}) == count);
      disc::detail::select_indices_known(policy, n, got, multiple_of{k});
      const auto w = disc::to_host(policy, want.view().first(count));
      REQUIRE(disc::to_host(policy, got) == w);
    }
    const auto sizes = random_integers<std::uint32_t>(n, n + 1, 0, 3);
    const auto ds = disc::to_buffer(policy, sizes);
    disc::buffer<std::uint32_t, M> a(policy, n + 1), b(policy, n + 1);
    const std::size_t total = disc::detail::range_offsets(policy, n, size_at{ds.view()}, a.view());
    disc::detail::range_offsets_known(policy, n, size_at{ds.view()}, b.view());
    const auto ha = disc::to_host(policy, a);
    REQUIRE(disc::to_host(policy, b) == ha);
    std::uint64_t sum = 0;
    for (std::size_t r = 0; r < n; ++r) {
      REQUIRE(ha[r] == sum);
      sum += sizes[r];
    }
    REQUIRE(ha[n] == sum);
    REQUIRE(total == sum);
  }
}

#ifndef NDEBUG
TEMPLATE_TEST_CASE("select_indices_known rejects a wrong count in builds without NDEBUG", "[core]",
                   DISC_TEST_POLICIES) {
  using M = disc::memory_space_t<TestType>;
  auto policy = make_policy<TestType>();
  for (std::size_t slots : {0u, 3u, 5u}) {  // 4 of [0, 10) are multiples of 3
    CAPTURE(slots);
    disc::buffer<std::uint32_t, M> out(policy, slots);
    REQUIRE_THROWS_WITH(disc::detail::select_indices_known(policy, 10, out, multiple_of{3}),
                        Catch::Contains("internal error: the caller's count is "
                                        + std::to_string(slots) + " but 4 indices"));
  }
}
#endif

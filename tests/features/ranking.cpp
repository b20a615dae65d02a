// Cosine scores against a double reference, top-k against a full stable sort, best_class with
// exclusions, and the dense similarity map.
#include "../support/test_support.hpp"

#include <disc/features.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

namespace features_ranking_test {

using disc_test::make_policy;

inline std::vector<float> ranking_gaussian(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> dist;
  std::vector<float> v(n);
  for (auto& x : v)
    x = dist(rng);
  return v;
}

inline double cosine(const float* a, const float* b, std::size_t c) {
  double d = 0, na = 0, nb = 0;
  for (std::size_t i = 0; i < c; ++i) {
    d += double(a[i]) * b[i];
    na += double(a[i]) * a[i];
    nb += double(b[i]) * b[i];
  }
  return na > 0 && nb > 0 ? d / std::sqrt(na * nb) : 0.0;
}

}  // namespace features_ranking_test

using namespace features_ranking_test;

TEMPLATE_TEST_CASE("cosine scores, top-k and best class match references", "[features]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  const std::size_t n = 3000, t = 7, c = 48, k = 10;
  auto bank_f = ranking_gaussian(n * c, 1);
  std::fill(bank_f.begin() + 5 * c, bank_f.begin() + 6 * c, 0.0f);        // a zero row scores 0
  std::copy(bank_f.begin(), bank_f.begin() + c, bank_f.begin() + 9 * c);  // a tie with row 0
  auto text = ranking_gaussian(t * c, 2);
  disc::feature_bank<disc::memory_space_t<TestType>> bank(policy, c);
  bank.append(policy, disc::to_buffer(policy, bank_f),
              disc::to_buffer(policy, std::vector<float>(n, 1.0f)));
  auto tb = disc::to_buffer(policy, text);
  disc::buffer<float, disc::memory_space_t<TestType>> scores(policy, n * t);
  disc::cosine_scores(policy, bank, tb, scores);
  auto s = disc::to_host(policy, scores);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t q = 0; q < t; ++q)
      REQUIRE(s[i * t + q] == Approx(cosine(&bank_f[i * c], &text[q * c], c)).margin(1e-5));

  disc::buffer<std::uint32_t, disc::memory_space_t<TestType>> ids(policy, t * k);
  disc::buffer<float, disc::memory_space_t<TestType>> vals(policy, t * k);
  disc::top_k(policy, scores, n, t, k, ids, vals);
  auto got = disc::to_host(policy, ids);
  for (std::size_t q = 0; q < t; ++q) {
    std::vector<std::uint32_t> order(n);
    std::iota(order.begin(), order.end(), 0u);
    std::stable_sort(order.begin(), order.end(),
                     [&](auto a, auto b) { return s[a * t + q] > s[b * t + q]; });
    for (std::size_t r = 0; r < k; ++r)
      REQUIRE(got[q * k + r] == order[r]);
  }
  // k > N pads with no_index.
  disc::buffer<std::uint32_t, disc::memory_space_t<TestType>> ids2(policy, t * 4);
  disc::buffer<float, disc::memory_space_t<TestType>> vals2(policy, t * 4);
  disc::top_k(policy, disc::view<const float>(scores.view()).first(3 * t), 3, t, 4, ids2, vals2);
  REQUIRE(disc::to_host(policy, ids2)[3] == disc::no_index);

  std::vector<std::uint8_t> excluded(t, 0);
  excluded[0] = excluded[3] = 1;
  disc::buffer<std::uint32_t, disc::memory_space_t<TestType>> best(policy, n);
  disc::buffer<float, disc::memory_space_t<TestType>> best_s(policy, n);
  disc::best_class(policy, scores, n, t, disc::to_buffer(policy, excluded), best, best_s);
  auto b = disc::to_host(policy, best);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t want = disc::no_index;
    for (std::uint32_t q = 0; q < t; ++q)
      if (!excluded[q] && (want == disc::no_index || s[i * t + q] > s[i * t + want])) want = q;
    REQUIRE(b[i] == want);
  }
}

TEMPLATE_TEST_CASE("a half bank ranks like a float bank", "[features]", DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  const std::size_t n = 500, t = 3, c = 64;
  auto f = ranking_gaussian(n * c, 3);
  auto text = ranking_gaussian(t * c, 4);
  disc::feature_bank<disc::memory_space_t<TestType>, disc::half> bank(policy, c);
  bank.append(policy, disc::to_buffer(policy, f), disc::to_buffer(policy, std::vector<float>(n)));
  disc::buffer<float, disc::memory_space_t<TestType>> scores(policy, n * t);
  disc::cosine_scores(policy, bank, disc::to_buffer(policy, text), scores);
  auto s = disc::to_host(policy, scores);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t q = 0; q < t; ++q)
      REQUIRE(s[i * t + q] == Approx(cosine(&f[i * c], &text[q * c], c)).margin(3e-3));
}

TEMPLATE_TEST_CASE("similarity maps: patch, nearest and bilinear", "[features]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  // 2 x 2 grid, C = 2, over a 4 x 4 image; text {1, 0}: patch cosines 1, 0, -1, 0.
  std::vector<float> f{1, 0, 0, 3, -2, 0, 0, -1}, text{2, 0};
  auto fb = disc::to_buffer(policy, f);
  auto tb = disc::to_buffer(policy, text);
  disc::patch_grid<float> grid{fb.view(), {}, 2, 2, 2, 4, 4};
  disc::buffer<float, disc::memory_space_t<TestType>> patch(policy, 4), img(policy, 16);
  disc::similarity_map(policy, grid, tb, patch, {}, disc::upsampling::none);
  REQUIRE(disc::to_host(policy, patch) == std::vector<float>{1, 0, -1, 0});
  disc::similarity_map(policy, grid, tb, img, {}, disc::upsampling::nearest);
  auto n = disc::to_host(policy, img);
  REQUIRE(n[0] == 1.0f);
  REQUIRE(n[15] == 0.0f);
  REQUIRE(n[8] == -1.0f);
  disc::similarity_map(policy, grid, tb, img, {}, disc::upsampling::bilinear);
  auto b = disc::to_host(policy, img);
  REQUIRE(b[0] == Approx(1.0));   // clamped corner
  REQUIRE(b[1] == Approx(0.75));  // x = 1.5 -> u = 0.25
  REQUIRE(b[5] == Approx(0.75 * 0.75 + 0.25 * 0.75 * 0.0 + 0.75 * 0.25 * -1.0));
}

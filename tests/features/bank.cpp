// feature_bank: every fusion rule on hand-computed sequences (ties in Q included), merges and
// merge chains, erase with remap, growth, and half storage.
#include "../support/test_support.hpp"

#include <disc/features.hpp>

#include <vector>

namespace features_bank_test {

using disc_test::make_policy;

// A 2-channel bank holding instances with features {1, 0}, {0, 1}, {2, 2}, quality 0.5 each.
template <class P, class T = float>
disc::feature_bank<disc::memory_space_t<P>, T> small_bank(const P& policy) {
  disc::feature_bank<disc::memory_space_t<P>, T> bank(policy, 2);
  std::vector<float> f{1, 0, 0, 1, 2, 2};
  std::vector<float> q{0.5f, 0.5f, 0.5f};
  bank.append(policy, disc::to_buffer(policy, f), disc::to_buffer(policy, q));
  return bank;
}

template <class P, class R, class B>
void fuse(const P& policy, B& bank, R rule, std::vector<std::uint32_t> t, std::vector<float> f,
          std::vector<float> q) {
  bank.fuse(policy, rule, disc::to_buffer(policy, t), disc::to_buffer(policy, f),
            disc::to_buffer(policy, q));
}

}  // namespace features_bank_test

using namespace features_bank_test;

TEMPLATE_TEST_CASE("keep_best_quality replaces only on strictly higher Q", "[features]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  auto bank = small_bank(policy);
  // Instance 0: tie (0.5, kept), then 0.9 ({3,3}), then a tie at 0.9 ({4,4}, first wins).
  // Instance 2: 0.2 (kept).
  fuse(policy, bank, disc::keep_best_quality{}, {0, 2, 0, 0}, {9, 9, 7, 7, 3, 3, 4, 4},
       {0.5f, 0.2f, 0.9f, 0.9f});
  auto f = disc::to_host(policy, bank.features());
  REQUIRE(f == std::vector<float>{3, 3, 0, 1, 2, 2});
  REQUIRE(disc::to_host(policy, bank.quality()) == std::vector<float>{0.9f, 0.5f, 0.5f});
  REQUIRE(disc::to_host(policy, bank.counts()) == std::vector<std::uint32_t>{4, 1, 2});
}

TEMPLATE_TEST_CASE("mean rules and EMA follow their formulas in batch order", "[features]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  {
    auto bank = small_bank(policy);
    // Instance 1 ({0,1}, W 0.5) absorbs {4,0}@1.5 then {0,4}@2: W 4,
    // f = (0.5*{0,1} + 1.5*{4,0} + 2*{0,4}) / 4 = {1.5, 2.125}.
    fuse(policy, bank, disc::quality_weighted_mean{}, {1, 1}, {4, 0, 0, 4}, {1.5f, 2.0f});
    auto f = disc::to_host(policy, bank.features());
    REQUIRE(f[2] == Approx(1.5));
    REQUIRE(f[3] == Approx(2.125));
    REQUIRE(disc::to_host(policy, bank.weight())[1] == Approx(4.0));
  }
  {
    auto bank = small_bank(policy);
    // Count mean of {2,2}, {4,0}, {0,4}, {6,6} = {3, 3}, whatever the qualities.
    fuse(policy, bank, disc::count_weighted_mean{}, {2, 2, 2}, {4, 0, 0, 4, 6, 6},
         {0.0f, 9.0f, 0.1f});
    auto f = disc::to_host(policy, bank.features());
    REQUIRE(f[4] == Approx(3.0));
    REQUIRE(f[5] == Approx(3.0));
  }
  {
    auto bank = small_bank(policy);
    // EMA on instance 0 ({1,0}): {10,0} -> 0.2*1 + 8 = 8.2; {0,10} -> 1.64, 8.
    fuse(policy, bank, disc::exponential_moving_average{}, {0, 0}, {10, 0, 0, 10}, {1.f, 1.f});
    auto f = disc::to_host(policy, bank.features());
    REQUIRE(f[0] == Approx(0.2 * 8.2));
    REQUIRE(f[1] == Approx(8.0));
  }
}

TEMPLATE_TEST_CASE("merge chains, erase remaps and growth", "[features]", DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  auto bank = small_bank(policy);
  // Chain 0 -> 1 -> 2 as successive merges under count_weighted_mean:
  // 1 := ({0,1} + {1,0}) / 2 = {.5,.5} (count 2); 2 := ({2,2} + 2 * {.5,.5}) / 3 = {1, 1}.
  std::vector<std::uint32_t> a{0}, b{1}, c{2};
  bank.merge(policy, disc::count_weighted_mean{}, disc::to_buffer(policy, a),
             disc::to_buffer(policy, b));
  bank.merge(policy, disc::count_weighted_mean{}, disc::to_buffer(policy, b),
             disc::to_buffer(policy, c));
  auto f = disc::to_host(policy, bank.features());
  REQUIRE(f[4] == Approx(1.0));
  REQUIRE(f[5] == Approx(1.0));
  REQUIRE(disc::to_host(policy, bank.counts())[2] == 3);
  std::vector<std::uint32_t> gone{1, 0, 1};
  auto remap = disc::to_host(policy, bank.erase(policy, disc::to_buffer(policy, gone)));
  using B = decltype(bank);
  REQUIRE(remap == std::vector<std::uint32_t>{B::erased, B::erased, 0});
  REQUIRE(bank.size() == 1);
  REQUIRE(disc::to_host(policy, bank.features()) == std::vector<float>{1, 1});

  // Growth: 1000 appends of one row keep every row and grow capacity geometrically.
  std::size_t reallocations = 0, cap = bank.capacity();
  for (int i = 0; i < 1000; ++i) {
    std::vector<float> row{float(i), -float(i)}, q{0.1f};
    bank.append(policy, disc::to_buffer(policy, row), disc::to_buffer(policy, q));
    if (bank.capacity() != cap) ++reallocations, cap = bank.capacity();
  }
  REQUIRE(bank.size() == 1001);
  REQUIRE(reallocations <= 8);
  auto all = disc::to_host(policy, bank.features());
  REQUIRE(all[2 * 1000] == 999.0f);
  REQUIRE(all[2 * 1000 + 1] == -999.0f);
}

TEMPLATE_TEST_CASE("unchecked append, fuse and merge equal the checked calls", "[features]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  auto a = small_bank(policy), b = small_bank(policy);
  const auto t = disc::to_buffer(policy, std::vector<std::uint32_t>{2, 0, 2});
  const auto f = disc::to_buffer(policy, std::vector<float>{4, 0, 0, 4, 6, 6});
  const auto q = disc::to_buffer(policy, std::vector<float>{0.7f, 0.2f, 0.9f});
  a.fuse(policy, disc::quality_weighted_mean{}, t, f, q);
  b.fuse(policy, disc::unchecked, disc::quality_weighted_mean{}, t, f, q);
  a.fuse(policy, disc::exponential_moving_average{}, t, f, q);
  b.fuse(policy, disc::unchecked, disc::exponential_moving_average{},
         disc::group_targets(policy, t.view()), f, q);
  a.append(policy, f, q);
  b.append(policy, disc::unchecked, f, q);
  const auto src = disc::to_buffer(policy, std::vector<std::uint32_t>{0, 4});
  const auto dst = disc::to_buffer(policy, std::vector<std::uint32_t>{1, 2});
  a.merge(policy, disc::count_weighted_mean{}, src, dst);
  b.merge(policy, disc::unchecked, disc::count_weighted_mean{}, src,
          disc::group_targets(policy, dst.view()));
  CHECK(disc::to_host(policy, a.features()) == disc::to_host(policy, b.features()));
  CHECK(disc::to_host(policy, a.quality()) == disc::to_host(policy, b.quality()));
  CHECK(disc::to_host(policy, a.weight()) == disc::to_host(policy, b.weight()));
  CHECK(disc::to_host(policy, a.counts()) == disc::to_host(policy, b.counts()));
  // Sizes are still checked; values are not.
  const auto short_q = disc::to_buffer(policy, std::vector<float>{0.5f});
  disc_test::require_disc_error([&] { b.append(policy, disc::unchecked, f, short_q); },
                                "disc::feature_bank::append: features has 6 values");
  disc_test::require_disc_error(
      [&] { b.fuse(policy, disc::unchecked, disc::keep_best_quality{}, src, f, q); },
      "disc::feature_bank::fuse: ");
  disc_test::require_disc_error(
      [&] { b.merge(policy, disc::unchecked, disc::keep_best_quality{}, src, t); },
      "disc::feature_bank::merge: ");
}

TEMPLATE_TEST_CASE("keep_best in a half bank; merge rejects clashes", "[features]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  auto bank = small_bank<TestType, disc::half>(policy);
  fuse(policy, bank, disc::keep_best_quality{}, {1}, {0.333f, 7.0f}, {0.6f});
  auto f = disc::to_host(policy, bank.features());
  REQUIRE(disc::to_float(f[2]) == Approx(0.333).margin(1e-3));
  REQUIRE(disc::to_float(f[3]) == 7.0f);
  std::vector<std::uint32_t> s{0, 1}, d{1, 2};
  disc_test::require_disc_error(
      [&] {
        bank.merge(policy, disc::keep_best_quality{}, disc::to_buffer(policy, s),
                   disc::to_buffer(policy, d));
      },
      "disc::feature_bank::merge: 1 pairs");
}

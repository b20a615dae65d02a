// disc::eval Hungarian assignment against brute force over all injections up to 8 x 8: seeded
// random real and integer (tie-rich) matrices, rectangular both ways, forbidden edges, empty.
#include "../support/test_support.hpp"

#include <disc/eval/hungarian.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

namespace eval_hungarian_test {

/// The best (forbidden count, cost) over every assignment of min(rows, cols) pairs, by
/// enumerating the permutations of the longer side.
inline std::pair<int, double> brute_force(const std::vector<double>& c, std::size_t rows,
                                          std::size_t cols) {
  const std::size_t n = std::min(rows, cols), m = std::max(rows, cols);
  std::vector<std::size_t> perm(m);
  std::iota(perm.begin(), perm.end(), 0);
  std::pair<int, double> best{std::numeric_limits<int>::max(), 0};
  do {
    int forbidden = 0;
    double cost = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double v = rows <= cols ? c[i * cols + perm[i]] : c[perm[i] * cols + i];
      if (std::isinf(v)) {
        ++forbidden;
      } else {
        cost += v;
      }
    }
    if (forbidden < best.first || (forbidden == best.first && cost < best.second)) {
      best = {forbidden, cost};
    }
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

/// Checks that `a` is a consistent matching and returns its (forbidden-free) cost sum.
inline double check_consistent(const disc::eval::assignment& a, const std::vector<double>& c,
                               std::size_t rows, std::size_t cols) {
  REQUIRE(a.row_to_col.size() == rows);
  REQUIRE(a.col_to_row.size() == cols);
  double sum = 0;
  std::size_t pairs = 0;
  for (std::size_t r = 0; r < rows; ++r) {
    const int col = a.row_to_col[r];
    if (col < 0) continue;
    REQUIRE(static_cast<std::size_t>(col) < cols);
    REQUIRE(a.col_to_row[static_cast<std::size_t>(col)] == static_cast<int>(r));
    REQUIRE(!std::isinf(c[r * cols + static_cast<std::size_t>(col)]));
    sum += c[r * cols + static_cast<std::size_t>(col)];
    ++pairs;
  }
  for (std::size_t k = 0; k < cols; ++k)
    if (a.col_to_row[k] >= 0)
      REQUIRE(a.row_to_col[static_cast<std::size_t>(a.col_to_row[k])] == int(k));
  CHECK(a.pairs == pairs);
  CHECK(a.total == Approx(sum).margin(1e-9));
  return sum;
}

}  // namespace eval_hungarian_test

TEST_CASE("min-cost assignment matches brute force up to 8 x 8", "[eval][hungarian]") {
  using namespace eval_hungarian_test;
  std::mt19937_64 rng(99);
  for (std::size_t rows = 1; rows <= 8; ++rows) {
    for (std::size_t cols = 1; cols <= 8; ++cols) {
      for (int trial = 0; trial < (rows * cols <= 36 ? 6 : 2); ++trial) {
        const int kind = trial % 3;  // reals, small integers (ties), reals with forbidden edges
        std::vector<double> c(rows * cols);
        for (auto& v : c) {
          if (kind == 1) {
            v = static_cast<double>(rng() % 3);
          } else {
            v = std::uniform_real_distribution<double>(-5, 5)(rng);
            if (kind == 2 && rng() % 3 == 0) v = std::numeric_limits<double>::infinity();
          }
        }
        INFO(rows << " x " << cols << ", kind " << kind);
        const auto a = disc::eval::min_cost_assignment(c, rows, cols);
        const double sum = check_consistent(a, c, rows, cols);
        const auto best = brute_force(c, rows, cols);
        CHECK(a.pairs == std::min(rows, cols) - static_cast<std::size_t>(best.first));
        CHECK(sum == Approx(best.second).margin(1e-9));
        if (kind == 1) CHECK(sum == best.second);  // integers: exact
      }
    }
  }
}

TEST_CASE("max-weight assignment, ties, forbidden and degenerate matrices", "[eval][hungarian]") {
  using namespace eval_hungarian_test;
  const double inf = std::numeric_limits<double>::infinity();
  SECTION("max weight is min cost of the negation") {
    std::mt19937_64 rng(5);
    for (std::size_t rows = 1; rows <= 7; ++rows) {
      for (std::size_t cols = 1; cols <= 7; ++cols) {
        std::vector<double> w(rows * cols), neg(rows * cols);
        for (std::size_t i = 0; i < w.size(); ++i) {
          w[i] = std::uniform_real_distribution<double>(0, 1)(rng);
          neg[i] = -w[i];
        }
        const auto a = disc::eval::max_weight_assignment(w, rows, cols);
        const auto best = brute_force(neg, rows, cols);
        CHECK(a.pairs == std::min(rows, cols));
        CHECK(a.total == Approx(-best.second).margin(1e-9));
      }
    }
  }
  SECTION("all ties: any full assignment") {
    const std::vector<double> c(5 * 3, 1.0);
    const auto a = disc::eval::min_cost_assignment(c, 5, 3);
    CHECK(a.pairs == 3);
    CHECK(a.total == 3.0);
    check_consistent(a, c, 5, 3);
  }
  SECTION("a known optimum, both orientations") {
    // rows 0..2 x cols 0..3; best: (0,1) + (1,0) + (2,3) = 1 + 2 + 0 = 3
    const std::vector<double> c = {4, 1, 3, 9, 2, 0, 5, 8, 3, 2, 2, 0};
    auto a = disc::eval::min_cost_assignment(c, 3, 4);
    CHECK(a.total == 3.0);
    std::vector<double> t(12);
    for (std::size_t r = 0; r < 3; ++r)
      for (std::size_t k = 0; k < 4; ++k)
        t[k * 3 + r] = c[r * 4 + k];
    const auto b = disc::eval::min_cost_assignment(t, 4, 3);
    CHECK(b.total == 3.0);
    CHECK(b.pairs == 3);
  }
  SECTION("forbidden edges: as many allowed pairs as possible, then least cost") {
    // Row 0 may only take column 0; the cheap (1, 0) must give way.
    const std::vector<double> c = {5, inf, inf, 0, 7, inf};
    const auto a = disc::eval::min_cost_assignment(c, 2, 3);
    CHECK(a.row_to_col == std::vector<std::int32_t>{0, 1});
    CHECK(a.total == 12.0);
    const std::vector<double> none = {inf, inf, inf, inf};
    const auto e = disc::eval::min_cost_assignment(none, 2, 2);
    CHECK(e.pairs == 0);
    CHECK(e.row_to_col == std::vector<std::int32_t>{-1, -1});
    const std::vector<double> w = {-inf, 1, 2, -inf};
    CHECK(disc::eval::max_weight_assignment(w, 2, 2).total == 3.0);
  }
  SECTION("empty and one-sided matrices") {
    const std::vector<double> empty;
    const auto a = disc::eval::min_cost_assignment(empty, 0, 0);
    CHECK(a.pairs == 0);
    const auto b = disc::eval::min_cost_assignment(empty, 3, 0);
    CHECK(b.row_to_col == std::vector<std::int32_t>{-1, -1, -1});
    CHECK(b.col_to_row.empty());
    const auto c = disc::eval::max_weight_assignment(empty, 0, 4);
    CHECK(c.col_to_row == std::vector<std::int32_t>(4, -1));
  }
  SECTION("errors") {
    const std::vector<double> c = {1, 2, 3};
    disc_test::require_disc_error([&] { (void)disc::eval::min_cost_assignment(c, 2, 2); },
                                  "3 entries, not 2 x 2");
    const std::vector<double> n = {1, std::nan(""), 3, 4};
    disc_test::require_disc_error([&] { (void)disc::eval::min_cost_assignment(n, 2, 2); },
                                  "entry (0, 1) is NaN");
    const std::vector<double> m = {1, 2, -inf, 4};
    disc_test::require_disc_error([&] { (void)disc::eval::min_cost_assignment(m, 2, 2); },
                                  "entry (1, 0) is -inf");
    const std::vector<double> p = {1, 2, inf, 4};
    disc_test::require_disc_error([&] { (void)disc::eval::max_weight_assignment(p, 2, 2); },
                                  "entry (1, 0) is +inf");
  }
}

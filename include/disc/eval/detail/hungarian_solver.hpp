// The O(n^2 m) shortest-augmenting-path Hungarian algorithm with potentials (Kuhn-Munkres in
// Jonker-Volgenant's form) for n <= m, over lexicographic costs (forbidden edges, cost) so that
// forbidden edges are avoided exactly rather than through a large finite penalty.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace disc::eval::detail {

/// A cost compared lexicographically: first the number of forbidden edges, then the sum of the
/// allowed costs. An ordered group, so the potentials' arithmetic is exact in the first part.
struct lex_cost {
  std::int64_t forbidden = 0;
  double cost = 0;
  friend lex_cost operator+(lex_cost a, lex_cost b) {
    return {a.forbidden + b.forbidden, a.cost + b.cost};
  }
  friend lex_cost operator-(lex_cost a, lex_cost b) {
    return {a.forbidden - b.forbidden, a.cost - b.cost};
  }
  friend bool operator<(lex_cost a, lex_cost b) {
    return a.forbidden < b.forbidden || (a.forbidden == b.forbidden && a.cost < b.cost);
  }
};

/// For an n x m cost matrix (n <= m, row-major, `forbidden(i, j)` marking the +inf entries), the
/// column of every row in a minimum assignment under lex_cost.
template <class Cost, class Forbidden>
std::vector<std::size_t> solve_assignment(std::size_t n, std::size_t m, Cost cost,
                                          Forbidden forbidden) {
  const lex_cost inf{std::numeric_limits<std::int64_t>::max() / 4, 0};
  auto a = [&](std::size_t i, std::size_t j) {
    return forbidden(i - 1, j - 1) ? lex_cost{1, 0} : lex_cost{0, cost(i - 1, j - 1)};
  };
  // 1-based as in the textbook form: column 0 is the virtual start of every augmenting path.
  std::vector<lex_cost> u(n + 1), v(m + 1), minv(m + 1);
  std::vector<std::size_t> p(m + 1, 0), way(m + 1, 0);
  std::vector<char> used(m + 1);
  for (std::size_t i = 1; i <= n; ++i) {
    p[0] = i;
    std::size_t j0 = 0;
    std::fill(minv.begin(), minv.end(), inf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[j0] = 1;
      const std::size_t i0 = p[j0];
      lex_cost delta = inf;
      std::size_t j1 = 0;
      for (std::size_t j = 1; j <= m; ++j) {
        if (used[j]) continue;
        const lex_cost cur = a(i0, j) - u[i0] - v[j];
        if (cur < minv[j]) minv[j] = cur, way[j] = j0;
        if (minv[j] < delta) delta = minv[j], j1 = j;
      }
      for (std::size_t j = 0; j <= m; ++j) {
        if (used[j]) {
          u[p[j]] = u[p[j]] + delta;
          v[j] = v[j] - delta;
        } else {
          minv[j] = minv[j] - delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const std::size_t j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<std::size_t> row_to_col(n, 0);
  for (std::size_t j = 1; j <= m; ++j)
    if (p[j] != 0) row_to_col[p[j] - 1] = j - 1;
  return row_to_col;
}

}  // namespace disc::eval::detail

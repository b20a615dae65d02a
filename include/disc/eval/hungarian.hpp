// Exact assignment for rectangular matrices (host code): the minimum-cost assignment and the
// maximum-weight helper that matches predicted to ground-truth objects.
#pragma once

#include <disc/core/error.hpp>
#include <disc/eval/detail/hungarian_solver.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace disc::eval {

/// An assignment of rows to columns: `row_to_col[r]` is r's column or -1, `col_to_row[c]` the
/// inverse; `pairs` assigned pairs whose costs (or weights) sum to `total`.
struct assignment {
  std::vector<std::int32_t> row_to_col;
  std::vector<std::int32_t> col_to_row;
  std::size_t pairs = 0;
  double total = 0;
};

namespace detail {

template <class Forbidden, class Cost>
assignment assign(std::size_t rows, std::size_t cols, Cost cost, Forbidden forbidden) {
  assignment out{std::vector<std::int32_t>(rows, -1), std::vector<std::int32_t>(cols, -1), 0, 0};
  if (rows == 0 || cols == 0) return out;
  const bool flip = rows > cols;  // the solver wants rows <= columns
  const std::size_t n = flip ? cols : rows, m = flip ? rows : cols;
  auto at = [&](std::size_t i, std::size_t j) {
    return flip ? cost(j, i) : cost(i, j);
  };
  auto off = [&](std::size_t i, std::size_t j) {
    return flip ? forbidden(j, i) : forbidden(i, j);
  };
  const auto match = solve_assignment(n, m, at, off);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t r = flip ? match[i] : i, c = flip ? i : match[i];
    if (forbidden(r, c)) continue;
    out.row_to_col[r] = static_cast<std::int32_t>(c);
    out.col_to_row[c] = static_cast<std::int32_t>(r);
  }
  for (std::size_t r = 0; r < rows; ++r) {  // summed in row order, independent of the solver
    if (out.row_to_col[r] < 0) continue;
    out.total += cost(r, static_cast<std::size_t>(out.row_to_col[r]));
    ++out.pairs;
  }
  return out;
}

inline void check_matrix(std::span<const double> m, std::size_t rows, std::size_t cols,
                         const char* where, double bad_infinity, const char* bad_name) {
  require(rows < (std::size_t{1} << 31) && cols < (std::size_t{1} << 31), where,
          "at most 2^31 - 1 rows and columns");
  require(m.size() == rows * cols, where,
          "the matrix has " + std::to_string(m.size()) + " entries, not " + std::to_string(rows)
              + " x " + std::to_string(cols));
  for (std::size_t i = 0; i < m.size(); ++i) {
    if (std::isnan(m[i]) || m[i] == bad_infinity) {
      throw error(where, "entry (" + std::to_string(i / cols) + ", " + std::to_string(i % cols)
                             + ") is " + (std::isnan(m[i]) ? "NaN" : bad_name));
    }
  }
}

}  // namespace detail

/// The assignment of min(rows, cols) rows to distinct columns of least total cost for the
/// row-major `cost` matrix (rows x cols, any shape). An entry of +inf is a forbidden edge: the
/// result first has as many allowed pairs as possible, then the least total cost among those,
/// and leaves rows or columns that only forbidden edges could fill unassigned (-1). Exact in
/// the sense of the Hungarian method: optimal up to floating-point rounding of the sums; among
/// equal optima one is chosen deterministically. O(min^2 max). Throws `disc::error`
/// ("disc::eval::min_cost_assignment: ...") for a size mismatch, a NaN or a -inf entry.
inline assignment min_cost_assignment(std::span<const double> cost, std::size_t rows,
                                      std::size_t cols) {
  detail::check_matrix(cost, rows, cols, "disc::eval::min_cost_assignment", -INFINITY, "-inf");
  return detail::assign(
      rows, cols, [&](std::size_t r, std::size_t c) { return cost[r * cols + c]; },
      [&](std::size_t r, std::size_t c) { return cost[r * cols + c] == INFINITY; });
}

/// The assignment of greatest total weight (min(rows, cols) pairs, as min_cost_assignment on
/// the negated weights); `total` is the sum of the assigned weights. -inf weights are forbidden
/// edges. Throws `disc::error` ("disc::eval::max_weight_assignment: ...") for a size mismatch,
/// a NaN or a +inf entry.
inline assignment max_weight_assignment(std::span<const double> weight, std::size_t rows,
                                        std::size_t cols) {
  detail::check_matrix(weight, rows, cols, "disc::eval::max_weight_assignment", INFINITY, "+inf");
  assignment a = detail::assign(
      rows, cols, [&](std::size_t r, std::size_t c) { return -weight[r * cols + c]; },
      [&](std::size_t r, std::size_t c) { return weight[r * cols + c] == -INFINITY; });
  a.total = -a.total;
  return a;
}

}  // namespace disc::eval

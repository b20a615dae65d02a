// Binary operators for reductions, scans and the hash map's insert_or_apply, and the small
// predicates that several modules hand to count_if, copy_if and select_indices.
#pragma once

#include <disc/core/config.hpp>
#include <disc/core/view.hpp>

#include <cstdint>

namespace disc {

/// a + b (of the usual arithmetic type, so a reduction may sum bytes into a std::size_t).
struct plus {
  template <class T, class U>
  DISC_HD constexpr auto operator()(const T& a, const U& b) const -> decltype(a + b) {
    return a + b;
  }
};

/// The smaller of a and b (a when equal).
struct minimum {
  template <class T>
  DISC_HD constexpr T operator()(const T& a, const T& b) const {
    return b < a ? b : a;
  }
};

/// The larger of a and b (a when equal).
struct maximum {
  template <class T>
  DISC_HD constexpr T operator()(const T& a, const T& b) const {
    return a < b ? b : a;
  }
};

/// a == b.
struct equal_to {
  template <class T>
  DISC_HD constexpr bool operator()(const T& a, const T& b) const {
    return a == b;
  }
};

/// x < bound, e.g. an index below a size.
template <class T>
struct is_less_than {
  T bound;
  template <class U>
  DISC_HD constexpr bool operator()(U x) const {
    return x < bound;
  }
};

/// x >= bound, e.g. an index out of range of a size.
template <class T>
struct is_at_least {
  T bound;
  template <class U>
  DISC_HD constexpr bool operator()(U x) const {
    return x >= bound;
  }
};

/// values[i]: an array as an index functor (the terms of a reduction over positions).
template <class T>
struct element_at {
  view<const T> values;
  DISC_HD T operator()(std::size_t i) const { return values[i]; }
};

/// values[i] != 0: the index predicate of select_indices over a flag or count array.
template <class T>
struct is_nonzero_at {
  view<const T> values;
  DISC_HD bool operator()(std::uint32_t i) const { return values[i] != 0; }
};

/// Whether sorted position i starts a run of equal values (the first, or unlike the one before).
template <class T>
struct is_run_head {
  view<const T> values;
  DISC_HD bool operator()(std::uint32_t i) const { return i == 0 || values[i] != values[i - 1]; }
};

}  // namespace disc

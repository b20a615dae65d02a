// Binary operators for reductions, scans and the hash map's insert_or_apply.
#pragma once

#include <disc/core/config.hpp>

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

}  // namespace disc

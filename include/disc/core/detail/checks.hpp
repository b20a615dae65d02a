// Argument checks shared by the bulk primitives.
#pragma once

#include <disc/core/error.hpp>

#include <cstddef>
#include <string>
#include <string_view>

namespace disc::detail {

inline void require_equal_sizes(std::size_t a, std::size_t b, std::string_view where,
                                std::string_view a_name, std::string_view b_name) {
  if (a != b) {
    throw error(where, std::string(a_name) + " has " + std::to_string(a) + " elements but "
                           + std::string(b_name) + " has " + std::to_string(b));
  }
}

inline void require_capacity(std::size_t needed, std::size_t have, std::string_view where,
                             std::string_view name) {
  if (have < needed) {
    throw error(where, std::string(name) + " holds " + std::to_string(have)
                           + " elements but the call may write " + std::to_string(needed));
  }
}

}  // namespace disc::detail

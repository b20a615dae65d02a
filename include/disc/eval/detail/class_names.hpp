// Class lists by name: the protocols' exclusion lists are given as class names, datasets as
// name tables in their own order.
#pragma once

#include <cctype>
#include <cstdint>
#include <initializer_list>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace disc::eval::detail {

/// `s` in lower case without leading and trailing blanks.
inline std::string normalised_name(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front())) != 0)
    s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back())) != 0)
    s.remove_suffix(1);
  std::string out(s);
  for (char& c : out)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

/// The indices of `names` equal to (or, with `substring`, containing) one of `words`,
/// ignoring case, ascending.
inline std::vector<std::int32_t> classes_named(std::span<const std::string> names,
                                               std::initializer_list<std::string_view> words,
                                               bool substring) {
  std::vector<std::int32_t> out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string n = normalised_name(names[i]);
    for (std::string_view w : words) {
      if (substring ? n.find(w) != std::string::npos : n == w) {
        out.push_back(static_cast<std::int32_t>(i));
        break;
      }
    }
  }
  return out;
}

}  // namespace disc::eval::detail

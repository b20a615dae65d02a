// Internals of the PLY reader: the header's formats, elements and properties.
#pragma once

#include <disc/io/detail/text.hpp>

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace disc::io::detail {

/// The PLY scalar types, with both spellings of each (char / int8, ..., double / float64).
enum class ply_type : std::uint8_t { int8, uint8, int16, uint16, int32, uint32, float32, float64 };

/// The type spelled `name`; false for an unknown name.
inline bool parse_ply_type(std::string_view name, ply_type& type) {
  struct spelling {
    std::string_view name;
    ply_type type;
  };
  static constexpr std::array<spelling, 16> spellings{{
      {"char", ply_type::int8},
      {"int8", ply_type::int8},
      {"uchar", ply_type::uint8},
      {"uint8", ply_type::uint8},
      {"short", ply_type::int16},
      {"int16", ply_type::int16},
      {"ushort", ply_type::uint16},
      {"uint16", ply_type::uint16},
      {"int", ply_type::int32},
      {"int32", ply_type::int32},
      {"uint", ply_type::uint32},
      {"uint32", ply_type::uint32},
      {"float", ply_type::float32},
      {"float32", ply_type::float32},
      {"double", ply_type::float64},
      {"float64", ply_type::float64},
  }};
  for (const spelling& s : spellings) {
    if (s.name == name) {
      type = s.type;
      return true;
    }
  }
  return false;
}

/// Bytes of one value of `type` in a binary PLY.
constexpr std::size_t size_of(ply_type type) {
  constexpr std::array<std::size_t, 8> sizes{1, 1, 2, 2, 4, 4, 4, 8};
  return sizes[static_cast<std::size_t>(type)];
}

/// One property of an element: a scalar, or a list (a count of `count_type`, then that many
/// values of `type`).
struct ply_property {
  std::string name;
  ply_type type = ply_type::float32;
  bool is_list = false;
  ply_type count_type = ply_type::uint8;
};

/// One element ("vertex", "face", ...) with its row count and properties, in file order.
struct ply_element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<ply_property> properties;

  /// True when every property is a scalar, so every row has the same size.
  [[nodiscard]] bool fixed_size() const {
    for (const ply_property& p : properties)
      if (p.is_list) return false;
    return true;
  }
  /// Bytes of one binary row; only meaningful when fixed_size().
  [[nodiscard]] std::size_t row_bytes() const {
    std::size_t n = 0;
    for (const ply_property& p : properties)
      n += size_of(p.type);
    return n;
  }
};

enum class ply_format { ascii, binary_little_endian };

/// A parsed header: where the body starts (byte offset, and the line it is on for ascii).
struct ply_header {
  ply_format format = ply_format::ascii;
  std::vector<ply_element> elements;
  std::size_t body_offset = 0;
  std::size_t body_line = 0;
};

/// Parses one "property" line (tokens after the keyword) into the last element of `h`.
inline void parse_ply_property(std::string_view line, std::size_t pos, std::size_t number,
                               ply_header& h, const source& src) {
  if (h.elements.empty()) src.fail_line(number, "property before any element");
  ply_property p;
  std::string_view type = next_token(line, pos);
  if (type == "list") {
    p.is_list = true;
    const std::string_view count_type = next_token(line, pos);
    if (!parse_ply_type(count_type, p.count_type) || p.count_type == ply_type::float32
        || p.count_type == ply_type::float64) {
      src.fail_line(number, "bad list count type '" + std::string(count_type) + "'");
    }
    type = next_token(line, pos);
  }
  if (!parse_ply_type(type, p.type)) {
    src.fail_line(number, "unknown property type '" + std::string(type) + "'");
  }
  p.name = std::string(next_token(line, pos));
  if (p.name.empty()) src.fail_line(number, "property without a name");
  h.elements.back().properties.push_back(std::move(p));
}

/// Parses one "element" line (tokens after the keyword) and appends the element to `h`.
inline void parse_ply_element(std::string_view line, std::size_t pos, std::size_t number,
                              ply_header& h, const source& src) {
  ply_element e;
  e.name = std::string(next_token(line, pos));
  const std::string_view count = next_token(line, pos);
  if (e.name.empty() || !parse_number(count, e.count)) {
    src.fail_line(number, "expected 'element <name> <count>'");
  }
  h.elements.push_back(std::move(e));
}

/// Parses the header of the PLY file held in `data`: the "ply" magic, the format (ascii or
/// binary_little_endian; binary_big_endian is rejected), elements, properties, comment and
/// obj_info lines, up to end_header. Lines may end in "\n" or "\r\n".
inline ply_header parse_ply_header(std::string_view data, const source& src) {
  ply_header h;
  std::size_t pos = 0, number = 0;
  std::string_view line;
  if (!next_line(data, pos, line) || line != "ply") src.fail("not a PLY file (no 'ply' magic)");
  number = 1;
  bool has_format = false;
  while (next_line(data, pos, line)) {
    ++number;
    std::size_t at = 0;
    const std::string_view keyword = next_token(line, at);
    if (keyword.empty() || keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "end_header") {
      if (!has_format) src.fail("PLY header has no format line");
      h.body_offset = pos;
      h.body_line = number + 1;
      return h;
    }
    if (keyword == "format") {
      const std::string_view format = next_token(line, at);
      if (format == "ascii") {
        h.format = ply_format::ascii;
      } else if (format == "binary_little_endian") {
        h.format = ply_format::binary_little_endian;
      } else if (format == "binary_big_endian") {
        src.fail("binary_big_endian PLY is not supported (convert it to binary_little_endian)");
      } else {
        src.fail_line(number, "unknown PLY format '" + std::string(format) + "'");
      }
      has_format = true;
    } else if (keyword == "element") {
      parse_ply_element(line, at, number, h, src);
    } else if (keyword == "property") {
      parse_ply_property(line, at, number, h, src);
    } else {
      src.fail_line(number, "unknown PLY header keyword '" + std::string(keyword) + "'");
    }
  }
  src.fail("PLY header has no end_header line");
}

}  // namespace disc::io::detail

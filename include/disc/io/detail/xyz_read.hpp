// Internals of the text point reader (.xyz, .txt, .pts).
#pragma once

#include <disc/core/vec.hpp>
#include <disc/io/detail/text.hpp>

#include <vector>

namespace disc::io::detail {

/// Reads whitespace- (or comma-) separated text, one point a line: the first three numbers of a
/// line are x, y, z and further columns are ignored. Blank lines and '#' comments are skipped,
/// and so is a first data line holding a single integer (the point count of .pts files).
inline std::vector<vec3f> read_xyz_data(std::string_view data, const source& src) {
  std::vector<vec3f> points;
  std::size_t pos = 0, number = 0;
  bool first = true;
  std::string_view line;
  while (next_line(data, pos, line)) {
    ++number;
    line = line.substr(0, line.find('#'));
    std::size_t at = 0;
    std::array<std::string_view, 3> tokens;
    std::size_t found = 0;
    for (; found < 3; ++found) {
      tokens[found] = next_token(line, at, true);
      if (tokens[found].empty()) break;
    }
    if (found == 0) continue;
    std::uint64_t count = 0;
    if (first && found == 1 && parse_number(tokens[0], count)) {
      first = false;
      continue;
    }
    first = false;
    if (found < 3) {
      src.fail_line(number, "expected 3 numbers (x y z), found " + std::to_string(found));
    }
    vec3f p;
    for (int a = 0; a < 3; ++a) {
      const std::string_view t = tokens[static_cast<std::size_t>(a)];
      if (!parse_number(t, p[a])) src.fail_line(number, not_a_number(t));
    }
    points.push_back(p);
  }
  return points;
}

}  // namespace disc::io::detail

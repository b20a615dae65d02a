// disc::io::read_poses: camera-to-world poses from a text trajectory file.
#pragma once

#include <disc/io/detail/text.hpp>

#include <array>
#include <filesystem>
#include <vector>

namespace disc::io {

/// A 4x4 matrix in row-major order: element (r, c) is `m[4 * r + c]`.
using pose_matrix = std::array<float, 16>;

/// The 4x4 identity.
inline constexpr pose_matrix identity_pose{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

/// Reads the row-major 4x4 matrices of a text file, 16 numbers per matrix however they are split
/// into lines: Replica/NICE-SLAM traj.txt (one matrix a line) and 7-Scenes frame-N.pose.txt (four
/// rows of four) both read. Blank lines are skipped. Throws disc::error for a missing file, a
/// malformed number (naming its line) or a count of numbers that is not a multiple of 16.
inline std::vector<pose_matrix> read_poses(const std::filesystem::path& file) {
  const detail::source src{"disc::io::read_poses", file};
  const std::string data = detail::read_file(src);
  std::vector<pose_matrix> poses;
  std::size_t pos = 0, number = 0, k = 0;
  std::string_view line;
  pose_matrix m{};
  while (detail::next_line(data, pos, line)) {
    ++number;
    std::size_t at = 0;
    for (std::string_view t = detail::next_token(line, at, true); !t.empty();
         t = detail::next_token(line, at, true)) {
      if (!detail::parse_number(t, m[k])) src.fail_line(number, detail::not_a_number(t));
      if (++k == 16) {
        poses.push_back(m);
        k = 0;
      }
    }
  }
  if (k != 0) {
    src.fail("holds " + std::to_string(poses.size() * 16 + k)
             + " numbers, not a whole number of 4x4 matrices");
  }
  return poses;
}

}  // namespace disc::io

// Internals of the dataset readers: numbered file listings, small text matrices, the few numbers
// of a JSON camera file, image sizes and pose checks.
#pragma once

#include <disc/geometry/camera.hpp>
#include <disc/io/detail/text.hpp>

#include <stb/stb_image.h>
#include <Eigen/Core>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

namespace disc::io::detail {

/// The files of `dir` named `prefix` + digits + `suffix`, keyed (and so ordered) by the number,
/// not by the name: ScanNet's 2.png comes before 10.png. Throws naming the directory when it is
/// missing, and naming both files when two spell the same number ("7.png" and "07.png").
inline std::map<std::int64_t, std::filesystem::path> numbered_files(
    std::string_view where, const std::filesystem::path& dir, std::string_view prefix,
    std::string_view suffix) {
  const source src{where, dir};
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) src.fail("no such directory");
  std::map<std::int64_t, std::filesystem::path> out;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.size() <= prefix.size() + suffix.size() || !name.starts_with(prefix)
        || !name.ends_with(suffix)) {
      continue;
    }
    const std::string_view digits =
        std::string_view(name).substr(prefix.size(), name.size() - prefix.size() - suffix.size());
    if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      continue;
    }
    std::int64_t id = 0;
    if (!parse_number(digits, id)) src.fail("frame number '" + std::string(digits) + "' too large");
    const auto [it, fresh] = out.emplace(id, entry.path());
    if (!fresh) {
      src.fail("both " + it->second.filename().string() + " and " + name + " are frame "
               + std::to_string(id));
    }
  }
  if (ec) src.fail("cannot be listed: " + ec.message());
  return out;
}

/// All the numbers of a text file (blank-, tab- or comma-separated), with line-numbered errors.
inline std::vector<double> read_numbers(std::string_view where, const std::filesystem::path& file) {
  const source src{where, file};
  const std::string data = read_file(src);
  std::vector<double> out;
  std::size_t pos = 0, number = 0;
  std::string_view line;
  while (next_line(data, pos, line)) {
    ++number;
    std::size_t at = 0;
    for (std::string_view t = next_token(line, at, true); !t.empty();
         t = next_token(line, at, true)) {
      double v = 0;
      if (!parse_number(t, v)) src.fail_line(number, not_a_number(t));
      out.push_back(v);
    }
  }
  return out;
}

/// A row-major 4 x 4 (16 numbers) or 3 x 3 (9 numbers) intrinsic matrix file as (fx, fy, cx, cy)
/// of a camera of the given size; throws naming the file for any other count, or values that make
/// no camera (validate's checks).
inline pinhole_camera read_intrinsic_matrix(std::string_view where,
                                            const std::filesystem::path& file, int width,
                                            int height) {
  const std::vector<double> m = read_numbers(where, file);
  const source src{where, file};
  const std::size_t n = m.size() == 16 ? 4 : m.size() == 9 ? 3 : 0;
  if (n == 0) {
    src.fail("holds " + std::to_string(m.size())
             + " numbers; an intrinsic matrix is 3 x 3 (9) or 4 x 4 (16)");
  }
  pinhole_camera c{static_cast<float>(m[0]),
                   static_cast<float>(m[n + 1]),
                   static_cast<float>(m[2]),
                   static_cast<float>(m[n + 2]),
                   width,
                   height};
  try {
    validate(c, where);
  } catch (const error&) {
    src.fail("fx = " + std::to_string(c.fx) + ", fy = " + std::to_string(c.fy) + ", cx = "
             + std::to_string(c.cx) + ", cy = " + std::to_string(c.cy) + " is not a camera");
  }
  return c;
}

/// The numeric value of `"key": number` in a JSON text, or nullopt when the key is absent. Enough
/// for Replica's flat cam_params.json; not a JSON parser.
inline std::optional<double> json_number(const source& src, std::string_view text,
                                         std::string_view key) {
  // Built piecewise: g++ 12's -Wrestrict misfires on "\"" + std::string(...) once inlined (GCC
  // bug 105329), which breaks -Werror builds such as nvcc's host pass of disc_replay.
  std::string quoted(1, '"');
  quoted += key;
  quoted += '"';
  std::size_t at = text.find(quoted);
  if (at == std::string_view::npos) return std::nullopt;
  at += quoted.size();
  const auto skip = [&] {
    while (at < text.size()
           && (text[at] == ' ' || text[at] == '\t' || text[at] == '\n' || text[at] == '\r'))
      ++at;
  };
  skip();
  if (at >= text.size() || text[at] != ':') src.fail("no ':' after " + quoted);
  ++at;
  skip();
  std::size_t end = at;
  while (end < text.size()
         && std::string_view("+-.0123456789eE").find(text[end]) != std::string_view::npos)
    ++end;
  double v = 0;
  if (!parse_number(text.substr(at, end - at), v)) src.fail(quoted + " is not a number");
  return v;
}

/// Width and height of an image file from its header (nothing decoded).
inline std::pair<int, int> image_size(std::string_view where, const std::filesystem::path& file) {
  int w = 0, h = 0, c = 0;
  if (stbi_info(file.string().c_str(), &w, &h, &c) == 0) {
    source{where, file}.fail(std::string("cannot decode the image header: ")
                             + stbi_failure_reason());
  }
  return {w, h};
}

/// Why `pose` is not a usable camera-to-world transform (non-finite, not rigid within
/// `tolerance`, bad last row), or an empty string when it is.
inline std::string pose_problem(const Eigen::Matrix4f& pose, float tolerance) {
  try {
    (void)to_rigid_transform(pose, "pose", tolerance);
  } catch (const error& e) {
    const std::string what = e.what();
    const std::size_t colon = what.find(": ");
    return colon == std::string::npos ? what : what.substr(colon + 2);
  }
  return {};
}

}  // namespace disc::io::detail

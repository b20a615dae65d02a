// Internals of open_tum: TUM RGB-D list files, associate.py's matching and pose interpolation.
#pragma once

#include <disc/io/detail/text.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <tuple>
#include <vector>

namespace disc::io::detail {

/// One line of rgb.txt / depth.txt: a time stamp and a file name relative to the sequence.
struct tum_image {
  double stamp = 0;
  std::string file;
  std::size_t line = 0;
};

/// One groundtruth.txt sample: time, translation and unit quaternion (x, y, z, w).
struct tum_pose {
  double stamp = 0;
  Eigen::Vector3d t;
  Eigen::Quaterniond q;
  std::size_t line = 0;
};

/// The data lines of a TUM list file (blank lines and '#' comments skipped) as their tokens,
/// with their line numbers.
inline std::vector<std::pair<std::size_t, std::vector<std::string_view>>> tum_lines(
    const std::string& data) {
  std::vector<std::pair<std::size_t, std::vector<std::string_view>>> out;
  std::size_t pos = 0, number = 0;
  std::string_view line;
  while (next_line(data, pos, line)) {
    ++number;
    if (const std::size_t hash = line.find('#'); hash != std::string_view::npos) {
      line = line.substr(0, hash);
    }
    std::vector<std::string_view> tokens;
    std::size_t at = 0;
    for (std::string_view t = next_token(line, at, true); !t.empty();
         t = next_token(line, at, true))
      tokens.push_back(t);
    if (!tokens.empty()) out.emplace_back(number, std::move(tokens));
  }
  return out;
}

/// Throws naming both lines when two entries share a time stamp (associate.py would keep only
/// the later one, silently). `items` must be sorted by stamp.
template <class T>
void tum_unique(const source& src, const std::vector<T>& items) {
  for (std::size_t i = 1; i < items.size(); ++i) {
    if (items[i].stamp == items[i - 1].stamp) {
      src.fail_line(
          std::max(items[i].line, items[i - 1].line),
          "time stamp repeats line " + std::to_string(std::min(items[i].line, items[i - 1].line)));
    }
  }
}

/// rgb.txt or depth.txt: "timestamp filename" lines, sorted by time stamp.
inline std::vector<tum_image> read_tum_images(std::string_view where,
                                              const std::filesystem::path& file) {
  const source src{where, file};
  std::vector<tum_image> out;
  const std::string data = read_file(src);  // the tokens view it
  for (const auto& [number, tokens] : tum_lines(data)) {
    if (tokens.size() != 2) {
      src.fail_line(
          number, "expected 2 fields (timestamp filename), found " + std::to_string(tokens.size()));
    }
    tum_image img{0, std::string(tokens[1]), number};
    if (!parse_number(tokens[0], img.stamp) || !std::isfinite(img.stamp)) {
      src.fail_line(number, not_a_number(tokens[0]));
    }
    out.push_back(std::move(img));
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const tum_image& a, const tum_image& b) { return a.stamp < b.stamp; });
  tum_unique(src, out);
  return out;
}

/// groundtruth.txt: "timestamp tx ty tz qx qy qz qw" lines, sorted by time stamp. Entries may
/// be non-finite (kept: frames that use them get an invalid pose); a quaternion whose norm is
/// not 1 within 1e-2 is an error.
inline std::vector<tum_pose> read_tum_groundtruth(std::string_view where,
                                                  const std::filesystem::path& file) {
  const source src{where, file};
  std::vector<tum_pose> out;
  const std::string data = read_file(src);  // the tokens view it
  for (const auto& [number, tokens] : tum_lines(data)) {
    if (tokens.size() != 8) {
      src.fail_line(number, "expected 8 fields (timestamp tx ty tz qx qy qz qw), found "
                                + std::to_string(tokens.size()));
    }
    double v[8];
    for (std::size_t k = 0; k < 8; ++k)
      if (!parse_number(tokens[k], v[k])) src.fail_line(number, not_a_number(tokens[k]));
    if (!std::isfinite(v[0])) src.fail_line(number, "time stamp is not finite");
    tum_pose p{v[0], {v[1], v[2], v[3]}, Eigen::Quaterniond(v[7], v[4], v[5], v[6]), number};
    const double norm = p.q.norm();
    if (std::isfinite(norm) && std::abs(norm - 1.0) > 1e-2) {
      src.fail_line(number, "quaternion norm " + std::to_string(norm) + " is not 1");
    }
    if (std::isfinite(norm)) p.q.normalize();
    out.push_back(p);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const tum_pose& a, const tum_pose& b) { return a.stamp < b.stamp; });
  tum_unique(src, out);
  return out;
}

/// associate.py's matching: every (a, b) with |a - b| < max_difference, taken greedily in order
/// of difference (ties by a, then b), each stamp used once; returned as index pairs (into
/// `first`, `second`) ordered by a. Both lists sorted by stamp.
inline std::vector<std::pair<std::size_t, std::size_t>> tum_associate(
    const std::vector<tum_image>& first, const std::vector<tum_image>& second,
    double max_difference) {
  std::vector<std::tuple<double, std::size_t, std::size_t>> candidates;
  std::size_t lo = 0;
  for (std::size_t i = 0; i < first.size(); ++i) {
    while (lo < second.size() && second[lo].stamp <= first[i].stamp - max_difference)
      ++lo;
    for (std::size_t j = lo; j < second.size() && second[j].stamp < first[i].stamp + max_difference;
         ++j) {
      const double d = std::abs(first[i].stamp - second[j].stamp);
      if (d < max_difference) candidates.emplace_back(d, i, j);
    }
  }
  std::sort(candidates.begin(), candidates.end());
  std::vector<char> used_a(first.size(), 0), used_b(second.size(), 0);
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (const auto& [d, i, j] : candidates) {
    if (used_a[i] || used_b[j]) continue;
    used_a[i] = used_b[j] = 1;
    out.emplace_back(i, j);
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// The camera-to-world pose at time t: linear in translation and slerp in rotation between the
/// groundtruth samples around t (the sample itself when t is one), or an explanation in
/// `problem` when t is outside the groundtruth's span or the samples around it are more than
/// `max_gap` seconds apart.
inline Eigen::Matrix4f tum_pose_at(const std::vector<tum_pose>& gt, double t, double max_gap,
                                   std::string& problem) {
  problem.clear();
  const auto it = std::lower_bound(gt.begin(), gt.end(), t,
                                   [](const tum_pose& p, double s) { return p.stamp < s; });
  Eigen::Vector3d pos;
  Eigen::Quaterniond rot;
  if (it != gt.end() && it->stamp == t) {
    pos = it->t;
    rot = it->q;
  } else if (it == gt.begin() || it == gt.end()) {
    problem =
        "no groundtruth pose around time " + std::to_string(t) + " (groundtruth spans "
        + (gt.empty() ? std::string("nothing")
                      : std::to_string(gt.front().stamp) + " .. " + std::to_string(gt.back().stamp))
        + ")";
    return Eigen::Matrix4f::Constant(std::numeric_limits<float>::quiet_NaN());
  } else {
    const tum_pose& a = *(it - 1);
    const tum_pose& b = *it;
    if (b.stamp - a.stamp > max_gap) {
      problem = "groundtruth gap of " + std::to_string(b.stamp - a.stamp) + " s around time "
                + std::to_string(t) + " (lines " + std::to_string(a.line) + ", "
                + std::to_string(b.line) + ")";
      return Eigen::Matrix4f::Constant(std::numeric_limits<float>::quiet_NaN());
    }
    const double s = (t - a.stamp) / (b.stamp - a.stamp);
    pos = (1 - s) * a.t + s * b.t;
    rot = a.q.slerp(s, b.q);
  }
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = rot.toRotationMatrix();
  m.topRightCorner<3, 1>() = pos;
  return m.cast<float>();
}

}  // namespace disc::io::detail

// Fuzzes disc::io::open_dataset's text parts on generated sequence folders: Replica traj.txt and
// cam_params.json, ScanNet pose and intrinsic files, 7-Scenes pose and camera-intrinsics files,
// TUM rgb.txt, depth.txt and groundtruth.txt (association and pose interpolation), and the frame
// numbers in the file names. Input: parts split at part_separator; part 0 is a header (format,
// image size, options), part 1 the frame numbers (blank separated), the rest the text files.
// Images are tiny generated PNGs: only their headers are read at open.
#include "fuzz_support.hpp"

#include <disc/io/dataset.hpp>

#include <cmath>

namespace {

namespace fs = std::filesystem;
using disc_fuzz::fuzz_fail;

/// Frame numbers of part 1: tokens of [0-9A-Za-z.-] (others dropped), at most 4 of 24 chars.
std::vector<std::string> frame_names(std::string_view text) {
  std::vector<std::string> names;
  std::string cur;
  const auto flush = [&] {
    if (!cur.empty() && names.size() < 4) names.push_back(cur.substr(0, 24));
    cur.clear();
  };
  for (char c : text) {
    const bool ok = (c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z')
                    || c == '-' || c == '.';
    if (ok) {
      cur += c;
    } else {
      flush();
    }
  }
  flush();
  if (names.empty()) names.push_back("0");
  return names;
}

void depth_png(const fs::path& p, int w, int h) {
  fs::create_directories(p.parent_path());
  const std::vector<std::uint16_t> v(static_cast<std::size_t>(w * h), 1000);
  disc::io::write_png16(p, w, h, v);
}

std::string_view part(const std::vector<std::string_view>& parts, std::size_t i) {
  return i < parts.size() ? parts[i] : std::string_view{};
}

/// Writes part i as `file` when the input has that part.
void text(const std::vector<std::string_view>& parts, std::size_t i, const fs::path& file) {
  if (i < parts.size()) disc_fuzz::write_file(file, parts[i]);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace disc_fuzz;
  const auto parts = split_parts(std::string_view(reinterpret_cast<const char*>(data), size), 12);
  const std::string_view head = part(parts, 0);
  const auto byte = [&](std::size_t i) {
    return i < head.size() ? static_cast<unsigned char>(head[i]) : 0u;
  };
  const auto format = static_cast<disc::io::dataset_format>(byte(0) % 4);
  const int w = 1 + static_cast<int>(byte(1) % 8), h = 1 + static_cast<int>(byte(2) % 8);
  const unsigned flags = byte(3);
  const fs::path base = scratch() / "ds";
  std::error_code ec;
  fs::remove_all(base, ec);
  const fs::path root =
      base / ((flags & 8) != 0 ? "rgbd_dataset_freiburg" + std::to_string(1 + byte(4) % 3) : "seq");
  fs::create_directories(root);
  const auto names = frame_names(part(parts, 1));
  const bool colour = (flags & 1) != 0;
  switch (format) {
    case disc::io::dataset_format::replica:
      for (const auto& n : names) {
        depth_png(root / "results" / ("depth" + n + ".png"), w, h);
        if (colour) write_file(root / "results" / ("frame" + n + ".jpg"), "");
      }
      text(parts, 2, root / "traj.txt");
      text(parts, 3, root / "cam_params.json");
      break;
    case disc::io::dataset_format::scannet:
      for (std::size_t k = 0; k < names.size(); ++k) {
        depth_png(root / "depth" / (names[k] + ".png"), w, h);
        if (colour) depth_png(root / "color" / (names[k] + ".jpg"), w + 1, h + 1);
        text(parts, 4 + k, root / "pose" / (names[k] + ".txt"));
      }
      text(parts, 2, root / "intrinsic" / "intrinsic_depth.txt");
      text(parts, 3, root / "intrinsic" / "intrinsic_color.txt");
      break;
    case disc::io::dataset_format::seven_scenes:
      for (std::size_t k = 0; k < names.size(); ++k) {
        depth_png(root / ("frame-" + names[k] + ".depth.png"), w, h);
        if (colour) write_file(root / ("frame-" + names[k] + ".color.png"), "");
        text(parts, 3 + k, root / ("frame-" + names[k] + ".pose.txt"));
      }
      text(parts, 2, root / "camera-intrinsics.txt");
      break;
    case disc::io::dataset_format::tum:
      text(parts, 2, root / "rgb.txt");
      text(parts, 3, root / "depth.txt");
      text(parts, 4, root / "groundtruth.txt");
      break;
  }
  disc::io::dataset_options options;
  if ((flags & 2) != 0) options.camera = disc::pinhole_camera{10.0f, 10.0f, 1.0f, 1.0f, w, h};
  if ((flags & 4) != 0) options.depth_scale = 1000.0f;
  if ((flags & 16) != 0) options.max_time_difference = 0.5 * (1 + byte(5));
  if ((flags & 32) != 0) options.max_pose_gap = byte(6) * 0.01;
  std::optional<disc::io::dataset> ds;
  if (!accepts([&] { ds.emplace(disc::io::open_dataset(root, format, options)); })) return 0;
  if (ds->frame_count() == 0) fuzz_fail("a dataset opened with no frames");
  for (std::size_t i = 0; i < ds->frame_count(); ++i) {
    const auto& f = ds->info(i);
    if (f.position != i) fuzz_fail("frame positions are not 0, 1, 2, ...");
    if (f.pose_valid && !f.pose.allFinite()) fuzz_fail("a non-finite pose is marked valid");
    if (f.pose_valid != f.pose_problem.empty()) fuzz_fail("pose_valid disagrees with pose_problem");
  }
  if (format != disc::io::dataset_format::tum) {  // TUM's image paths come from the input
    for (std::size_t i = 0; i < std::min<std::size_t>(ds->frame_count(), 2); ++i) {
      accepts([&] { (void)ds->frame(i, {true, true, true}); });
    }
  }
  return 0;
}

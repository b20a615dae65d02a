// disc::io::open_scannet: ScanNet scenes exported by ScanNet's SensReader (export_sens).
#pragma once

#include <disc/io/datasets/common.hpp>

#include <filesystem>
#include <string>

namespace disc::io {

/// Opens a ScanNet export: `depth/N.png` (16-bit millimetres), `color/N.jpg` (optional per
/// frame), `pose/N.txt` (camera-to-world 4 x 4), `intrinsic/intrinsic_depth.txt` (4 x 4 K of the
/// depth camera; the image size is the first depth image's) and, when present with colour
/// images, `intrinsic/intrinsic_color.txt` (color_camera(), sized like the first colour image).
/// N has no zero padding; frames are ordered by number (2 before 10). Poses of lost tracking
/// (`-inf` entries) are kept with pose_valid = false. Throws disc::error naming the file for a
/// missing folder, pose or intrinsics file, a malformed one (line numbers), or a colour image
/// without depth.
inline dataset open_scannet(const std::filesystem::path& root, const dataset_options& o = {}) {
  constexpr const char* where = "disc::io::open_scannet";
  dataset_contents c{dataset_format::scannet, root, {}, {}, 1000.0f, 0, {}, {}};
  const auto depth = detail::numbered_files(where, root / "depth", "", ".png");
  std::error_code ec;
  std::map<std::int64_t, std::filesystem::path> color;
  if (std::filesystem::exists(root / "color", ec)) {
    color = detail::numbered_files(where, root / "color", "", ".jpg");
  }
  for (const auto& [id, p] : color) {
    if (!depth.contains(id)) detail::source{where, p}.fail("has no depth image");
  }
  for (const auto& [id, p] : depth) {
    frame_info f;
    f.position = c.frames.size();
    f.id = id;
    f.name = p.stem().string();
    f.depth_file = p;
    if (const auto it = color.find(id); it != color.end()) f.color_file = it->second;
    f.pose = detail::read_pose_file(where, root / "pose" / (f.name + ".txt"));
    detail::check_frame_pose(f, o.pose_tolerance);
    c.frames.push_back(std::move(f));
  }
  if (o.depth_scale) c.depth_scale = *o.depth_scale;
  if (c.frames.empty()) detail::source{where, root / "depth"}.fail("holds no depth images");
  const auto [w, h] = detail::image_size(where, c.frames.front().depth_file);
  c.camera = o.camera ? *o.camera
                      : detail::read_intrinsic_matrix(
                          where, root / "intrinsic" / "intrinsic_depth.txt", w, h);
  const std::filesystem::path kc = root / "intrinsic" / "intrinsic_color.txt";
  if (!color.empty() && std::filesystem::exists(kc, ec)) {
    const auto [cw, ch] = detail::image_size(where, color.begin()->second);
    c.color_camera = detail::read_intrinsic_matrix(where, kc, cw, ch);
  }
  return dataset(std::move(c));
}

}  // namespace disc::io

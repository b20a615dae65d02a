// disc::io::open_7scenes: one Microsoft 7-Scenes sequence folder.
#pragma once

#include <disc/io/datasets/common.hpp>

#include <filesystem>
#include <string>

namespace disc::io {

/// The 7-Scenes Kinect camera: 640 x 480, fx = fy = 585, cx = 320, cy = 240.
inline constexpr pinhole_camera seven_scenes_default_camera{585.0f, 585.0f, 320.0f,
                                                            240.0f, 640,    480};

/// Opens a 7-Scenes sequence folder: `frame-NNNNNN.depth.png` (16-bit millimetres, 65535 =
/// invalid), `frame-NNNNNN.color.png` or `.color.jpg` (optional), `frame-NNNNNN.pose.txt`
/// (camera-to-world 4 x 4), and `camera-intrinsics.txt` (3 x 3 K; when absent, the camera above,
/// noted in notes()). The image size is the first depth image's. Frames are the depth images
/// ordered by number. Throws disc::error naming the file for a missing folder or pose file, a
/// malformed pose or intrinsics file (line numbers), or a colour image without depth.
inline dataset open_7scenes(const std::filesystem::path& root, const dataset_options& o = {}) {
  constexpr const char* where = "disc::io::open_7scenes";
  dataset_contents c{dataset_format::seven_scenes, root, {}, {}, 1000.0f, 65535, {}, {}};
  const auto depth = detail::numbered_files(where, root, "frame-", ".depth.png");
  auto color = detail::numbered_files(where, root, "frame-", ".color.png");
  for (auto& [id, p] : detail::numbered_files(where, root, "frame-", ".color.jpg")) {
    if (!color.emplace(id, p).second) {
      detail::source{where, p}.fail("frame " + std::to_string(id) + " has both .png and .jpg");
    }
  }
  for (const auto& [id, p] : color) {
    if (!depth.contains(id)) detail::source{where, p}.fail("has no depth image");
  }
  for (const auto& [id, p] : depth) {
    frame_info f;
    f.position = c.frames.size();
    f.id = id;
    f.name = p.filename().string().substr(0, p.filename().string().size() - 10);
    f.depth_file = p;
    if (const auto it = color.find(id); it != color.end()) f.color_file = it->second;
    f.pose = detail::read_pose_file(where, root / (f.name + ".pose.txt"));
    detail::check_frame_pose(f, o.pose_tolerance);
    c.frames.push_back(std::move(f));
  }
  if (o.depth_scale) c.depth_scale = *o.depth_scale;
  if (c.frames.empty()) detail::source{where, root}.fail("holds no frame-*.depth.png");
  const auto [w, h] = detail::image_size(where, c.frames.front().depth_file);
  const std::filesystem::path k = root / "camera-intrinsics.txt";
  std::error_code ec;
  if (o.camera) {
    c.camera = *o.camera;
  } else if (std::filesystem::exists(k, ec)) {
    c.camera = detail::read_intrinsic_matrix(where, k, w, h);
  } else {
    c.camera = seven_scenes_default_camera;
    c.camera.width = w;
    c.camera.height = h;
    c.notes.push_back("no camera-intrinsics.txt: fx = fy = 585, cx = 320, cy = 240");
  }
  return dataset(std::move(c));
}

}  // namespace disc::io

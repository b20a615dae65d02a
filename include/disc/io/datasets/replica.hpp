// disc::io::open_replica: Replica sequences in the NICE-SLAM layout.
#pragma once

#include <disc/io/datasets/common.hpp>
#include <disc/io/trajectory.hpp>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>

namespace disc::io {

/// NICE-SLAM's Replica camera: 1200 x 680, fx = fy = 600, cx = 599.5, cy = 339.5.
inline constexpr pinhole_camera replica_default_camera{600.0f, 600.0f, 599.5f, 339.5f, 1200, 680};
/// NICE-SLAM's Replica depth scale (value / 6553.5 = metres).
inline constexpr float replica_default_depth_scale = 6553.5f;

/// Opens `root` laid out as NICE-SLAM's Replica: `results/depthNNNNNN.png` (16-bit),
/// `results/frameNNNNNN.jpg` (or .png; optional per frame), `traj.txt` (line n = the row-major
/// camera-to-world matrix of frame n), and `cam_params.json` (`"w", "h", "fx", "fy", "cx", "cy",
/// "scale"`; when absent, NICE-SLAM's values above, noted in notes()). Frames are the depth
/// images ordered by number; frame n takes pose n, so a folder holding only some frames still
/// gets the right poses. Throws disc::error naming the file for a missing results/ or traj.txt,
/// a traj.txt with fewer poses than the highest frame number needs, a colour image without its
/// depth image, a malformed cam_params.json, or a camera size that differs from the images'.
inline dataset open_replica(const std::filesystem::path& root, const dataset_options& o = {}) {
  constexpr const char* where = "disc::io::open_replica";
  dataset_contents c{dataset_format::replica, root, {}, {}, replica_default_depth_scale, 0, {}, {}};
  const auto depth = detail::numbered_files(where, root / "results", "depth", ".png");
  auto color = detail::numbered_files(where, root / "results", "frame", ".jpg");
  for (auto& [id, p] : detail::numbered_files(where, root / "results", "frame", ".png")) {
    if (!color.emplace(id, p).second) {
      detail::source{where, p}.fail("frame " + std::to_string(id) + " has both .jpg and .png");
    }
  }
  for (const auto& [id, p] : color) {
    if (!depth.contains(id)) detail::source{where, p}.fail("has no depth image");
  }
  const std::filesystem::path traj = root / "traj.txt";
  const std::vector<pose_matrix> poses = read_poses(traj);
  for (const auto& [id, p] : depth) {
    if (static_cast<std::size_t>(id) >= poses.size()) {
      detail::source{where, traj}.fail("holds " + std::to_string(poses.size()) + " poses but frame "
                                       + std::to_string(id) + " needs line "
                                       + std::to_string(static_cast<std::uint64_t>(id) + 1));
    }
    frame_info f;
    f.position = c.frames.size();
    f.id = id;
    f.name = p.stem().string();
    f.depth_file = p;
    if (const auto it = color.find(id); it != color.end()) f.color_file = it->second;
    const pose_matrix& m = poses[static_cast<std::size_t>(id)];
    for (int r = 0; r < 4; ++r)
      for (int k = 0; k < 4; ++k)
        f.pose(r, k) = m[static_cast<std::size_t>(4 * r + k)];
    detail::check_frame_pose(f, o.pose_tolerance);
    c.frames.push_back(std::move(f));
  }
  pinhole_camera cam = replica_default_camera;
  const std::filesystem::path params = root / "cam_params.json";
  std::error_code ec;
  if (std::filesystem::exists(params, ec)) {
    const detail::source src{where, params};
    const std::string text = detail::read_file(src);
    const auto get = [&](const char* key) {
      const auto v = detail::json_number(src, text, key);
      if (!v) src.fail(std::string("has no \"") + key + "\"");
      return *v;
    };
    const auto size = [&](const char* key) {
      const double v = get(key);
      if (!(v >= 1 && v <= 1e6 && v == std::floor(v))) {
        src.fail(std::string("\"") + key + "\" must be a positive whole number of pixels");
      }
      return static_cast<int>(v);
    };
    cam = {static_cast<float>(get("fx")),
           static_cast<float>(get("fy")),
           static_cast<float>(get("cx")),
           static_cast<float>(get("cy")),
           size("w"),
           size("h")};
    c.depth_scale = static_cast<float>(get("scale"));
  } else {
    c.notes.push_back("no cam_params.json: NICE-SLAM's Replica camera and depth scale 6553.5");
  }
  if (o.depth_scale) c.depth_scale = *o.depth_scale;
  if (c.frames.empty()) detail::source{where, root / "results"}.fail("holds no depth images");
  c.camera = o.camera.value_or(cam);
  const auto [w, h] = detail::image_size(where, c.frames.front().depth_file);
  if (w != c.camera.width || h != c.camera.height) {
    detail::source{where, c.frames.front().depth_file}.fail(
        "is " + std::to_string(w) + " x " + std::to_string(h) + " but the camera is "
        + std::to_string(c.camera.width) + " x " + std::to_string(c.camera.height));
  }
  return dataset(std::move(c));
}

}  // namespace disc::io

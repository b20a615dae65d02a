// disc::io::open_tum: TUM RGB-D sequences (rgb.txt, depth.txt, groundtruth.txt).
#pragma once

#include <disc/io/datasets/common.hpp>
#include <disc/io/datasets/detail/tum_parse.hpp>

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace disc::io {

/// A TUM RGB-D camera of the published calibration table (distortion is not modelled).
struct tum_camera_entry {
  const char* key;  ///< what the sequence name holds: "freiburg1", "freiburg2", "freiburg3"
  pinhole_camera camera;
};

/// TUM's calibrated intrinsics (cvg.cit.tum.de/data/datasets/rgbd-dataset/file_formats), 640 x
/// 480. The depth images are registered to the colour images, so one camera serves both.
inline constexpr std::array<tum_camera_entry, 3> tum_cameras{{
    {"freiburg1", {517.3f, 516.5f, 318.6f, 255.3f, 640, 480}},
    {"freiburg2", {520.9f, 521.0f, 325.1f, 249.7f, 640, 480}},
    {"freiburg3", {535.4f, 539.2f, 320.1f, 247.6f, 640, 480}},
}};

/// The table camera of a sequence name ("rgbd_dataset_freiburg1_desk": freiburg1; "fr2_xyz":
/// freiburg2), or nullopt when the name names no Freiburg camera.
inline std::optional<pinhole_camera> tum_camera_for(std::string_view sequence) {
  for (const auto& e : tum_cameras) {
    const std::string_view key = e.key;
    const std::string short_key = "fr" + std::string(key.substr(8));
    if (sequence.find(key) != std::string_view::npos
        || sequence.find(short_key) != std::string_view::npos) {
      return e.camera;
    }
  }
  return std::nullopt;
}

/// Opens a TUM RGB-D sequence folder. depth.txt and rgb.txt ("timestamp filename" lines, `#`
/// comments) are associated as TUM's associate.py does: pairs closer than
/// o.max_time_difference (0.02 s), greedily by difference, each image used once; depth images
/// without a colour partner are left out and counted in notes(). Frames are ordered by the
/// colour time stamp (associate.py's order); frame_info::timestamp is the depth time stamp,
/// color_timestamp the colour one, id the position. Poses come from groundtruth.txt
/// ("timestamp tx ty tz qx qy qz qw", camera-to-world), interpolated at the depth time stamp
/// (translation linearly, rotation by slerp) between the two samples around it; frames outside
/// the groundtruth's span or across a gap longer than o.max_pose_gap (0.1 s) get pose_valid =
/// false. The camera is o.camera, else the tum_cameras entry the folder name names (an error
/// when it names none); depth scale 5000. Throws disc::error naming the file and line for a
/// missing list file, a malformed line, a repeated time stamp, or a quaternion that is not unit.
inline dataset open_tum(const std::filesystem::path& root, const dataset_options& o = {}) {
  constexpr const char* where = "disc::io::open_tum";
  require(std::isfinite(o.max_time_difference) && o.max_time_difference > 0, where,
          "max_time_difference must be positive and finite");
  require(o.max_pose_gap >= 0, where, "max_pose_gap must be non-negative");
  dataset_contents c{dataset_format::tum, root, {}, {}, 5000.0f, 0, {}, {}};
  const auto rgb = detail::read_tum_images(where, root / "rgb.txt");
  const auto depth = detail::read_tum_images(where, root / "depth.txt");
  const auto gt = detail::read_tum_groundtruth(where, root / "groundtruth.txt");
  const auto pairs = detail::tum_associate(rgb, depth, o.max_time_difference);
  for (const auto& [i, j] : pairs) {
    frame_info f;
    f.position = c.frames.size();
    f.id = static_cast<std::int64_t>(f.position);
    f.depth_file = root / depth[j].file;
    f.color_file = root / rgb[i].file;
    f.name = f.depth_file.stem().string();
    f.timestamp = depth[j].stamp;
    f.color_timestamp = rgb[i].stamp;
    std::string problem;
    f.pose = detail::tum_pose_at(gt, depth[j].stamp, o.max_pose_gap, problem);
    if (problem.empty()) {
      detail::check_frame_pose(f, o.pose_tolerance);
    } else {
      f.pose_valid = false;
      f.pose_problem = problem;
    }
    c.frames.push_back(std::move(f));
  }
  if (pairs.size() < depth.size()) {
    c.notes.push_back(std::to_string(depth.size() - pairs.size()) + " of "
                      + std::to_string(depth.size()) + " depth images have no colour image within "
                      + std::to_string(o.max_time_difference) + " s and were left out");
  }
  if (o.depth_scale) c.depth_scale = *o.depth_scale;
  if (c.frames.empty()) {
    detail::source{where, root}.fail("no depth image of depth.txt pairs with a colour image");
  }
  std::string sequence = root.filename().string();
  if (sequence.empty()) sequence = root.parent_path().filename().string();
  const auto table = tum_camera_for(sequence);
  if (!o.camera && !table) {
    detail::source{where, root}.fail(
        "the folder name names no Freiburg camera (freiburg1/2/3 or fr1/2/3); pass "
        "dataset_options::camera");
  }
  c.camera = o.camera ? *o.camera : *table;
  return dataset(std::move(c));
}

}  // namespace disc::io

// disc::io::dataset: one RGB-D sequence on disk (Replica, ScanNet, TUM RGB-D, 7-Scenes) as a
// camera, a depth scale and a list of frames whose images are read on demand.
#pragma once

#include <disc/geometry/camera.hpp>
#include <disc/io/color_image.hpp>
#include <disc/io/datasets/detail/files.hpp>
#include <disc/io/datasets/png16.hpp>
#include <disc/io/depth_image.hpp>

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace disc::io {

/// The on-disk layouts open_dataset reads.
enum class dataset_format { replica, scannet, tum, seven_scenes };

/// The CLI name of a format: "replica", "scannet", "tum", "7scenes".
constexpr const char* to_string(dataset_format f) {
  switch (f) {
    case dataset_format::replica:
      return "replica";
    case dataset_format::scannet:
      return "scannet";
    case dataset_format::tum:
      return "tum";
    case dataset_format::seven_scenes:
      return "7scenes";
  }
  return "?";
}

/// Parses a format name: "replica", "scannet", "tum", "7scenes" (also "7-scenes" and
/// "seven_scenes"), in any case. Throws disc::error listing the names otherwise.
inline dataset_format parse_dataset_format(std::string_view name) {
  std::string s(name);
  for (char& c : s)
    c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  if (s == "replica") return dataset_format::replica;
  if (s == "scannet") return dataset_format::scannet;
  if (s == "tum") return dataset_format::tum;
  if (s == "7scenes" || s == "7-scenes" || s == "seven_scenes") return dataset_format::seven_scenes;
  throw error("disc::io::parse_dataset_format",
              "unknown dataset format '" + std::string(name)
                  + "' (expected replica, scannet, tum or 7scenes)");
}

/// What a dataset knows of one frame before any image is read.
struct frame_info {
  std::size_t position = 0;  ///< index in the dataset, 0 .. frame_count() - 1
  std::int64_t id = 0;       ///< the frame number of the file names (TUM: the position)
  std::string name;  ///< "depth000012" (Replica), "12" (ScanNet), "frame-000012", TUM: depth stem
  std::optional<double> timestamp;        ///< seconds (TUM's depth time stamp), else none
  std::optional<double> color_timestamp;  ///< TUM: the associated colour image's time stamp
  std::filesystem::path depth_file;       ///< 16-bit depth PNG
  std::filesystem::path color_file;       ///< colour image, empty when the frame has none
  Eigen::Matrix4f pose = Eigen::Matrix4f::Identity();  ///< camera-to-world, as read
  bool pose_valid = true;    ///< false: pose is non-finite, not rigid, or unknown
  std::string pose_problem;  ///< why pose_valid is false (empty otherwise)
};

/// Which parts dataset::frame reads.
struct frame_parts {
  bool metres = true;  ///< depth in metres (rgbd_frame::depth)
  bool raw = false;    ///< the 16-bit depth values as stored (rgbd_frame::raw_depth)
  bool color = false;  ///< the decoded colour image (rgbd_frame::color)
};

/// One frame read from disk.
struct rgbd_frame {
  frame_info info;
  depth_image depth;                 ///< metres (0 = invalid); empty unless parts.metres
  gray16_image raw_depth;            ///< stored values; empty unless parts.raw
  std::optional<color_image> color;  ///< set only when parts.color and the frame has colour
};

/// Everything open_dataset learns of a sequence, from which a dataset is built.
struct dataset_contents {
  dataset_format format = dataset_format::replica;
  std::filesystem::path root;
  pinhole_camera camera;                       ///< of the depth images
  std::optional<pinhole_camera> color_camera;  ///< when colour differs from depth (ScanNet)
  float depth_scale = 1;                       ///< stored value per metre
  std::uint16_t invalid_depth = 0;             ///< a non-zero stored value marking invalid pixels
  std::vector<frame_info> frames;              ///< ordered; position must be the index
  std::vector<std::string> notes;              ///< what the reader assumed or left out
};

/// An opened RGB-D sequence. Frames are listed at open (file names, poses, time stamps); images
/// are decoded only by frame(), read_depth() and read_color(). Copyable; the const methods
/// share no state of their own, so frames may be read from several threads.
class dataset {
 public:
  /// Validates `c`: the camera, a positive finite scale, frame positions 0, 1, ...
  explicit dataset(dataset_contents c) : c_(std::move(c)) {
    constexpr const char* where = "disc::io::dataset";
    validate(c_.camera, where);
    if (c_.color_camera) validate(*c_.color_camera, where);
    require(std::isfinite(c_.depth_scale) && c_.depth_scale > 0, where,
            "depth scale must be positive and finite, got " + std::to_string(c_.depth_scale));
    for (std::size_t i = 0; i < c_.frames.size(); ++i) {
      require(c_.frames[i].position == i, where, "frame positions must be 0, 1, 2, ...");
    }
  }

  [[nodiscard]] dataset_format format() const noexcept { return c_.format; }
  [[nodiscard]] const std::filesystem::path& root() const noexcept { return c_.root; }
  [[nodiscard]] std::size_t frame_count() const noexcept { return c_.frames.size(); }
  /// The pinhole camera of the depth images (and of colour, unless color_camera() is set).
  [[nodiscard]] const pinhole_camera& camera() const noexcept { return c_.camera; }
  /// The colour camera where it differs from camera() (ScanNet's 1296 x 968 colour).
  [[nodiscard]] const std::optional<pinhole_camera>& color_camera() const noexcept {
    return c_.color_camera;
  }
  /// Stored depth values per metre: 6553.5 Replica, 1000 ScanNet and 7-Scenes, 5000 TUM.
  [[nodiscard]] float depth_scale() const noexcept { return c_.depth_scale; }
  /// The non-zero stored value marking invalid depth (65535 in 7-Scenes), or 0 (0 always is).
  [[nodiscard]] std::uint16_t invalid_depth() const noexcept { return c_.invalid_depth; }
  [[nodiscard]] std::span<const frame_info> frames() const noexcept { return c_.frames; }
  /// Frame i's listing; throws disc::error when i >= frame_count().
  [[nodiscard]] const frame_info& info(std::size_t i) const {
    check(i, "disc::io::dataset::info");
    return c_.frames[i];
  }
  /// The number of frames whose pose is valid.
  [[nodiscard]] std::size_t valid_pose_count() const noexcept {
    std::size_t n = 0;
    for (const auto& f : c_.frames)
      n += f.pose_valid ? 1 : 0;
    return n;
  }
  /// What the reader assumed (default intrinsics) or left out (unassociated TUM images).
  [[nodiscard]] const std::vector<std::string>& notes() const noexcept { return c_.notes; }

  /// Frame i's depth in metres (value / depth_scale(); 0 and invalid_depth() read as 0).
  /// Throws disc::error naming the file when it is missing, undecodable, or not the camera's
  /// size.
  [[nodiscard]] depth_image read_depth(std::size_t i) const {
    const frame_info& f = info(i);
    depth_image d = read_depth_png(f.depth_file, c_.depth_scale, c_.invalid_depth);
    check_size(f.depth_file, d.width, d.height, c_.camera);
    return d;
  }
  /// Frame i's stored 16-bit depth values (for depth_view::scaled); throws as read_depth.
  [[nodiscard]] gray16_image read_raw_depth(std::size_t i) const {
    const frame_info& f = info(i);
    gray16_image d = read_png16(f.depth_file, false, "disc::io::dataset::read_raw_depth");
    check_size(f.depth_file, d.width, d.height, c_.camera);
    return d;
  }
  /// Frame i's colour image; throws disc::error when the frame has none, or as
  /// read_color_image, or when it is not the (colour) camera's size.
  [[nodiscard]] color_image read_color(std::size_t i) const {
    const frame_info& f = info(i);
    require(!f.color_file.empty(), "disc::io::dataset::read_color",
            "frame " + std::to_string(i) + " (" + f.name + ") has no colour image");
    color_image img = read_color_image(f.color_file);
    check_size(f.color_file, img.width, img.height, c_.color_camera.value_or(c_.camera));
    return img;
  }
  /// Frame i with the parts asked for (colour only when the frame has a colour file).
  [[nodiscard]] rgbd_frame frame(std::size_t i, frame_parts parts = {}) const {
    rgbd_frame out{info(i), {}, {}, std::nullopt};
    if (parts.metres) out.depth = read_depth(i);
    if (parts.raw) out.raw_depth = read_raw_depth(i);
    if (parts.color && !out.info.color_file.empty()) out.color = read_color(i);
    return out;
  }

 private:
  void check(std::size_t i, const char* where) const {
    require(i < c_.frames.size(), where,
            "frame " + std::to_string(i) + " of a dataset of " + std::to_string(c_.frames.size())
                + " frames");
  }
  static void check_size(const std::filesystem::path& file, int w, int h,
                         const pinhole_camera& cam) {
    if (w != cam.width || h != cam.height) {
      detail::source{"disc::io::dataset", file}.fail(
          "is " + std::to_string(w) + " x " + std::to_string(h) + " but the camera is "
          + std::to_string(cam.width) + " x " + std::to_string(cam.height));
    }
  }

  dataset_contents c_;
};

/// Options of open_dataset; every field has the format's default when left unset.
struct dataset_options {
  std::optional<pinhole_camera> camera;  ///< replaces the intrinsics the reader would use
  std::optional<float> depth_scale;      ///< replaces the format's depth scale
  double max_time_difference = 0.02;     ///< TUM: colour-depth association window, seconds
  double max_pose_gap = 0.1;  ///< TUM: longest groundtruth gap a pose is interpolated across
  float pose_tolerance = rigid_tolerance;  ///< rigidity tolerance of the pose checks
};

namespace detail {

/// Sets f.pose_valid / f.pose_problem from the pose's checks.
inline void check_frame_pose(frame_info& f, float tolerance) {
  f.pose_problem = pose_problem(f.pose, tolerance);
  f.pose_valid = f.pose_problem.empty();
}

/// A 4 x 4 pose matrix file (ScanNet pose/N.txt, 7-Scenes frame-N.pose.txt) as a matrix.
inline Eigen::Matrix4f read_pose_file(std::string_view where, const std::filesystem::path& file) {
  const std::vector<double> v = read_numbers(where, file);
  if (v.size() != 16) {
    source{where, file}.fail("holds " + std::to_string(v.size())
                             + " numbers; a pose is a 4 x 4 matrix (16)");
  }
  Eigen::Matrix4f m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      m(r, c) = static_cast<float>(v[static_cast<std::size_t>(4 * r + c)]);
  return m;
}

/// The camera of the options, or `fallback`, sized like the first depth image; throws when the
/// dataset has no frame.
inline pinhole_camera sized_camera(std::string_view where, const std::filesystem::path& root,
                                   const dataset_contents& c, const dataset_options& o,
                                   pinhole_camera fallback) {
  if (c.frames.empty()) source{where, root}.fail("holds no frames");
  const auto [w, h] = image_size(where, c.frames.front().depth_file);
  pinhole_camera cam = o.camera.value_or(fallback);
  if (!o.camera) {
    cam.width = w;
    cam.height = h;
  }
  return cam;
}

}  // namespace detail

}  // namespace disc::io

// disc::io depth PNGs, trajectories and backprojection, on the real Replica and 7-Scenes frames.
#include "../support/test_support.hpp"

#include <disc/io.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

namespace io_depth_image_test {

/// The shared data folder beside the checkout.
inline std::filesystem::path data_dir() {
  return std::filesystem::path(DISC_TEST_DATA_DIR);
}

/// A unique path under the temp directory holding `content`; the caller removes it.
inline std::filesystem::path write_temp(const std::string& extension, const std::string& content) {
  static std::mt19937_64 rng{std::random_device{}()};
  const std::filesystem::path p = std::filesystem::temp_directory_path()
                                  / ("disc_io_depth_" + std::to_string(rng()) + extension);
  std::ofstream(p, std::ios::binary) << content;
  return p;
}

/// The per-pixel formula, written out independently of backproject.
inline disc::vec3f direct(float z, int u, int v, float fx, float fy, float cx, float cy,
                          const disc::io::pose_matrix& m) {
  const double x = (u - double(cx)) * z / fx, y = (v - double(cy)) * z / fy;
  double w[3];
  for (int r = 0; r < 3; ++r) {
    w[r] = m[4 * r] * x + m[4 * r + 1] * y + m[4 * r + 2] * z + m[4 * r + 3];
  }
  return {float(w[0]), float(w[1]), float(w[2])};
}

}  // namespace io_depth_image_test

using namespace io_depth_image_test;

TEST_CASE("read_depth_png reads the Replica frame in metres", "[io]") {
  const auto depth =
      disc::io::read_depth_png(data_dir() / "replica_room0/results/depth000000.png", 6553.5f);
  REQUIRE(depth.width == 1200);
  REQUIRE(depth.height == 680);
  REQUIRE(depth.metres.size() == 1200u * 680u);
  std::size_t valid = 0;
  float lo = 1e9f, hi = 0;
  std::size_t bad = 0;
  for (float d : depth.metres) {
    bad += std::isfinite(d) && d >= 0 ? 0 : 1;
    if (d > 0) {
      ++valid;
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
  }
  REQUIRE(bad == 0);
  INFO("valid " << valid << " range [" << lo << ", " << hi << "]");
  REQUIRE(valid > depth.metres.size() / 2);  // a rendered room: nearly every pixel is valid
  REQUIRE(lo > 0.1f);
  REQUIRE(hi < 10.0f);
  // a value is a multiple of 1 / 6553.5
  const float q = depth.at(600, 340) * 6553.5f;
  REQUIRE(std::abs(q - std::round(q)) < 1e-2f);
}

TEST_CASE("read_depth_png reads 7-Scenes millimetres with 65535 invalid", "[io]") {
  const std::filesystem::path file = data_dir() / "7scenes_subset/frame-000000.depth.png";
  const auto raw = disc::io::read_depth_png(file, 1000.0f);
  const auto depth = disc::io::read_depth_png(file, 1000.0f, 65535);
  REQUIRE((depth.width == 640 && depth.height == 480));
  std::size_t invalid = 0, flagged = 0, bad = 0;
  for (std::size_t i = 0; i < depth.metres.size(); ++i) {
    const float d = depth.metres[i];
    if (d == 0) ++invalid;
    if (d > 0 && !(d > 0.2f && d < 10.0f && raw.metres[i] == d)) ++bad;
    if (d == 0 && raw.metres[i] != 0) {
      ++flagged;
      if (raw.metres[i] != 65.535f) ++bad;
    }
  }
  INFO("invalid " << invalid << ", of them 65535: " << flagged);
  REQUIRE(bad == 0);
  REQUIRE(invalid < depth.metres.size() / 2);
}

TEST_CASE("read_depth_png errors name the file", "[io]") {
  const std::filesystem::path missing = data_dir() / "no_such_depth.png";
  disc_test::require_disc_error([&] { (void)disc::io::read_depth_png(missing, 1000); },
                                "disc::io::read_depth_png: " + missing.string() + ": no such file");
  const std::filesystem::path png = data_dir() / "replica_room0/results/depth000000.png";
  disc_test::require_disc_error([&] { (void)disc::io::read_depth_png(png, 0); },
                                "depth scale must be positive");
  const std::filesystem::path colour = data_dir() / "7scenes_subset/frame-000000.color.jpg";
  disc_test::require_disc_error([&] { (void)disc::io::read_depth_png(colour, 1000); },
                                colour.string() + ": not a 16-bit image");
  const std::filesystem::path junk = write_temp(".png", "this is not an image");
  disc_test::require_disc_error([&] { (void)disc::io::read_depth_png(junk, 1000); },
                                junk.string() + ": cannot decode the image");
  std::filesystem::remove(junk);
}

TEST_CASE("read_poses reads Replica and 7-Scenes layouts", "[io]") {
  const auto traj = disc::io::read_poses(data_dir() / "replica_room0/traj.txt");
  REQUIRE(traj.size() == 20);
  for (const auto& m : traj) {
    REQUIRE(std::abs(m[15] - 1.0f) < 1e-6f);
    for (int r = 0; r < 3; ++r) {  // a rotation: unit rows
      const float n =
          m[4 * r] * m[4 * r] + m[4 * r + 1] * m[4 * r + 1] + m[4 * r + 2] * m[4 * r + 2];
      REQUIRE(std::abs(n - 1.0f) < 1e-4f);
    }
  }
  REQUIRE(std::abs(traj[0][3] - 3.452987416f) < 1e-6f);
  const auto seven = disc::io::read_poses(data_dir() / "7scenes_subset/frame-000000.pose.txt");
  REQUIRE(seven.size() == 1);
  const std::filesystem::path bad = write_temp(".txt", "1 2 3\n4 5 x\n");
  disc_test::require_disc_error([&] { (void)disc::io::read_poses(bad); },
                                bad.string() + ": line 2: 'x' is not a number");
  const std::filesystem::path short_file = write_temp(".txt", "1 2 3\n");
  disc_test::require_disc_error([&] { (void)disc::io::read_poses(short_file); },
                                "holds 3 numbers, not a whole number of 4x4 matrices");
  std::filesystem::remove(bad);
  std::filesystem::remove(short_file);
}

TEST_CASE("backproject matches the pinhole formula on the Replica frame", "[io]") {
  const auto depth =
      disc::io::read_depth_png(data_dir() / "replica_room0/results/depth000000.png", 6553.5f);
  const auto pose = disc::io::read_poses(data_dir() / "replica_room0/traj.txt").at(0);
  const float fx = 600, fy = 600, cx = 599.5f, cy = 339.5f;
  const auto points = disc::io::backproject(depth, fx, fy, cx, cy, pose);
  std::size_t valid = 0;
  for (float d : depth.metres)
    valid += d > 0 ? 1 : 0;
  REQUIRE(points.size() == valid);
  // row-major order of the valid pixels: map a few pixels to their output index
  const int pixels[][2] = {{0, 0}, {599, 339}, {1199, 679}, {17, 400}, {1000, 3}};
  for (const auto& px : pixels) {
    const int u = px[0], v = px[1];
    const float z = depth.at(u, v);
    if (z <= 0) continue;
    std::size_t index = 0;
    for (int i = 0; i < v * depth.width + u; ++i)
      index += depth.metres[static_cast<std::size_t>(i)] > 0 ? 1 : 0;
    const disc::vec3f want = direct(z, u, v, fx, fy, cx, cy, pose);
    INFO("pixel " << u << ", " << v);
    REQUIRE(disc::norm(points[index] - want) < 1e-5f * (1 + disc::norm(want)));
  }
  // identity pose: camera frame; and the Eigen overload agrees with the array one
  Eigen::Matrix4f eigen_pose;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      eigen_pose(r, c) = pose[static_cast<std::size_t>(4 * r + c)];
  REQUIRE(disc::io::backproject(depth, fx, fy, cx, cy, eigen_pose) == points);
  const auto camera = disc::io::backproject(depth, fx, fy, cx, cy);
  REQUIRE(camera.front().z == depth.metres.front());
  disc_test::require_disc_error([&] { (void)disc::io::backproject(depth, 0, fy, cx, cy); },
                                "disc::io::backproject: focal lengths must be positive");
}

TEST_CASE("backproject skips invalid and non-finite depths", "[io]") {
  disc::io::depth_image d{3, 2, {0, 1, std::nanf(""), 2, -1, INFINITY}};
  const auto points = disc::io::backproject(d, 1, 1, 0, 0);
  REQUIRE(points.size() == 2);
  REQUIRE(points[0] == disc::vec3f{1, 0, 1});
  REQUIRE(points[1] == disc::vec3f{0, 2, 2});
}

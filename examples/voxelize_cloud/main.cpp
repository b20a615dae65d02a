// disc_voxelize: the occupied voxels of a point file or a depth image.
//
//   disc_voxelize INPUT --voxel-size S [--backend host|cuda] [--output OUT.ply]
//                 [--intrinsics fx,fy,cx,cy --depth-scale K [--depth-invalid V]
//                  [--pose-file traj.txt [--pose-index i]]]
//
// INPUT is a PLY or text point file (.ply, .xyz, .txt, .pts), or a 16-bit depth PNG, which is
// backprojected with the given intrinsics (and camera-to-world pose). Prints a summary; the last
// line is exactly "voxels: N". Exit status: 0 done, 1 disc::error (or other failure), 2 usage.
#include <disc/core.hpp>
#include <disc/io.hpp>
#include <disc/voxel.hpp>

#include "common/cli.hpp"

#include <charconv>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace {

using namespace disc_examples;

constexpr const char* usage =
    "usage: disc_voxelize INPUT --voxel-size S [--backend host|cuda] [--output OUT.ply]\n"
    "                     [--intrinsics fx,fy,cx,cy --depth-scale K [--depth-invalid V]\n"
    "                      [--pose-file traj.txt [--pose-index i]]]\n"
    "INPUT: .ply, .xyz, .txt or .pts point file, or a 16-bit depth .png (needs --intrinsics and\n"
    "--depth-scale: metres = value / K; V marks invalid pixels besides 0)\n";

struct options {
  std::string input, output, pose_file, backend = "host";
  float voxel_size = 0, depth_scale = 0;
  std::optional<std::vector<float>> intrinsics;
  unsigned depth_invalid = 0;
  std::size_t pose_index = 0;
};

options parse_args(int argc, char** argv) {
  options o;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    const auto value = [&] {
      return flag_value(argc, argv, i);
    };
    if (arg == "--voxel-size")
      o.voxel_size = parse<float>(value(), arg);
    else if (arg == "--backend")
      o.backend = value();
    else if (arg == "--output")
      o.output = value();
    else if (arg == "--intrinsics")
      o.intrinsics = parse_list(value(), arg);
    else if (arg == "--depth-scale")
      o.depth_scale = parse<float>(value(), arg);
    else if (arg == "--depth-invalid")
      o.depth_invalid = parse<unsigned>(value(), arg);
    else if (arg == "--pose-file")
      o.pose_file = value();
    else if (arg == "--pose-index")
      o.pose_index = parse<std::size_t>(value(), arg);
    else
      take_input(arg, o.input);
  }
  require_input_and_backend(o.input, o.backend);
  if (!(o.voxel_size > 0)) throw usage_error{"--voxel-size must be given and positive"};
  if (o.intrinsics && o.intrinsics->size() != 4) throw usage_error{"--intrinsics is fx,fy,cx,cy"};
  if (o.depth_invalid > 65535) throw usage_error{"--depth-invalid is a 16-bit value"};
  return o;
}

bool is_png(const std::string& path) {
  return path.size() > 4 && (path.ends_with(".png") || path.ends_with(".PNG"));
}

/// The input points: a point file as read, or a depth image backprojected.
std::vector<disc::vec3f> load_points(const options& o) {
  if (!is_png(o.input)) return disc::io::read_point_cloud(o.input).points;
  if (!o.intrinsics || !(o.depth_scale > 0)) {
    throw usage_error{"a depth PNG needs --intrinsics and a positive --depth-scale"};
  }
  disc::io::pose_matrix pose = disc::io::identity_pose;
  if (!o.pose_file.empty()) {
    const auto poses = disc::io::read_poses(o.pose_file);
    disc::require(o.pose_index < poses.size(), "disc_voxelize",
                  o.pose_file + " holds " + std::to_string(poses.size()) + " poses, no index "
                      + std::to_string(o.pose_index));
    pose = poses[o.pose_index];
  }
  const auto depth =
      disc::io::read_depth_png(o.input, o.depth_scale, static_cast<std::uint16_t>(o.depth_invalid));
  const std::vector<float>& k = *o.intrinsics;
  return disc::io::backproject(depth, k[0], k[1], k[2], k[3], pose);
}

/// Voxelizes on `policy`, prints the summary and writes the output file if asked.
template <class Policy>
std::size_t voxelize_and_report(const Policy& policy, const options& o,
                                const std::vector<disc::vec3f>& points) {
  const auto start = std::chrono::steady_clock::now();
  auto input = disc::to_buffer(policy, points);
  auto grid = disc::voxelize(policy, input, o.voxel_size);
  policy.synchronize();
  std::printf("voxelize (%s, voxel size %g): %.2f ms (with the upload)\n", o.backend.c_str(),
              double(o.voxel_size), ms_since(start));
  std::printf("skipped non-finite: %zu\n", grid.skipped_non_finite);
  if (!o.output.empty()) {
    const std::vector<disc::vec3f> centroids = disc::to_host(policy, grid.centroids);
    const std::vector<std::uint32_t> counts = disc::to_host(policy, grid.counts);
    disc::io::write_ply(o.output, centroids, {{"count", counts}});
    std::printf("wrote %s (centroids with a count property)\n", o.output.c_str());
  }
  return grid.size();
}

int run(const options& o) {
  if (o.backend == "cuda" && !DISC_HAS_CUDA) {
    throw disc::error("disc_voxelize", "--backend cuda needs a CUDA build (this one is host-only)");
  }
  const auto start = std::chrono::steady_clock::now();
  const std::vector<disc::vec3f> points = load_points(o);
  std::printf("read %s: %zu points in %.2f ms\n", o.input.c_str(), points.size(), ms_since(start));
  std::size_t voxels = 0;
  if (o.backend == "cuda") {
#if DISC_HAS_CUDA
    voxels = voxelize_and_report(disc::cuda{}, o, points);
#endif
  } else {
    voxels = voxelize_and_report(disc::host{}, o, points);
  }
  std::printf("voxels: %zu\n", voxels);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return disc_examples::run_main("disc_voxelize", usage,
                                 [&] { return run(parse_args(argc, argv)); });
}

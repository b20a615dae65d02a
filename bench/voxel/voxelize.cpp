// voxelize of real frames (Replica 1200x680, 816 k points; 7-Scenes 640x480) at 0.025 m, by both
// methods on both backends.
#include "support/harness.hpp"

#include <disc/io/depth_image.hpp>
#include <disc/io/trajectory.hpp>
#include <disc/voxel.hpp>

#include <string>

namespace voxelize_bench {

/// The world-frame points of frame 0 of a shared sequence (0: Replica room0, 1: 7-Scenes).
std::vector<disc::vec3f> frame_points(int dataset) {
  const std::string root = DISC_DATA_DIR;
  if (dataset == 0) {
    auto depth = disc::io::read_depth_png(root + "/replica_room0/results/depth000000.png", 6553.5f);
    auto poses = disc::io::read_poses(root + "/replica_room0/traj.txt");
    return disc::io::backproject(depth, 600.0f, 600.0f, 599.5f, 339.5f, poses.at(0));
  }
  auto depth =
      disc::io::read_depth_png(root + "/7scenes_subset/frame-000000.depth.png", 1000.0f, 65535);
  auto pose = disc::io::read_poses(root + "/7scenes_subset/frame-000000.pose.txt");
  return disc::io::backproject(depth, 585.0f, 585.0f, 320.0f, 240.0f, pose.at(0));
}

template <class P>
void voxelize_frame(benchmark::State& state, const P& policy) {
  auto host_points = frame_points(static_cast<int>(state.range(0)));
  auto method = state.range(1) == 0 ? disc::voxelize_method::sort : disc::voxelize_method::hash;
  auto points = disc::to_buffer(policy, host_points);
  std::size_t voxels = 0;
  disc_bench::timed_loop(
      state, policy, [] {},
      [&] {
        voxels = disc::voxelize(policy, points, 0.025f, {false, method}).size();
      });
  state.counters["points"] = static_cast<double>(host_points.size());
  state.counters["voxels"] = static_cast<double>(voxels);
  state.SetLabel(std::string(state.range(0) == 0 ? "replica" : "7scenes")
                 + (state.range(1) == 0 ? "/sort" : "/hash"));
}

DISC_BENCH_BACKENDS(voxelize_frame, [](benchmark::internal::Benchmark* b) {
  b->Args({0, 0})->Args({0, 1})->Args({1, 0})->Args({1, 1})->Iterations(20);
});

}  // namespace voxelize_bench

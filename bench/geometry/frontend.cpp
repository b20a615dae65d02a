// The geometry front end on real frames (Replica 1200x680, 7-Scenes 640x480) with 50 synthetic
// rectangular masks in a label image: the whole of disc::run_frontend (filters, back-projection,
// batched DBSCAN, per-segment voxels with normals) and each stage alone.
#include "support/harness.hpp"

#include <disc/geometry.hpp>
#include <disc/io/depth_image.hpp>
#include <disc/io/trajectory.hpp>
#include <disc/map/frontend.hpp>

#include <random>
#include <string>

namespace geometry_frontend_bench {

struct frame {
  disc::pinhole_camera camera;
  disc::io::depth_image depth;
  Eigen::Matrix4f pose;
  std::vector<std::int32_t> labels;
};

/// Frame 0 of a shared sequence (0: Replica room0, 1: 7-Scenes) with 50 overlapping rectangles
/// painted in order into a label image (later ones on top; ~10 % of pixels stay unlabelled).
inline frame load(int dataset) {
  const std::string root = DISC_DATA_DIR;
  frame f;
  disc::io::pose_matrix p;
  if (dataset == 0) {
    f.depth = disc::io::read_depth_png(root + "/replica_room0/results/depth000000.png", 6553.5f);
    f.camera = {600.0f, 600.0f, 599.5f, 339.5f, f.depth.width, f.depth.height};
    p = disc::io::read_poses(root + "/replica_room0/traj.txt").at(0);
  } else {
    f.depth =
        disc::io::read_depth_png(root + "/7scenes_subset/frame-000000.depth.png", 1000.0f, 65535);
    f.camera = {585.0f, 585.0f, 320.0f, 240.0f, f.depth.width, f.depth.height};
    p = disc::io::read_poses(root + "/7scenes_subset/frame-000000.pose.txt").at(0);
  }
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      f.pose(r, c) = p[static_cast<std::size_t>(4 * r + c)];
  const int w = f.camera.width, h = f.camera.height;
  f.labels.assign(f.camera.pixel_count(), 0);
  std::mt19937 rng(42);
  for (int k = 1; k <= 50; ++k) {
    const int bw = std::uniform_int_distribution<int>(w / 20, w / 3)(rng);
    const int bh = std::uniform_int_distribution<int>(h / 20, h / 3)(rng);
    const int u0 = std::uniform_int_distribution<int>(0, w - bw)(rng);
    const int v0 = std::uniform_int_distribution<int>(0, h - bh)(rng);
    for (int v = v0; v < v0 + bh; ++v)
      for (int u = u0; u < u0 + bw; ++u)
        f.labels[static_cast<std::size_t>(v * w + u)] = k;
  }
  return f;
}

template <class P>
void frontend(benchmark::State& state, const P& policy) {
  const frame f = load(static_cast<int>(state.range(0)));
  const int stage = static_cast<int>(state.range(1));
  auto depth_buf = disc::to_buffer(policy, f.depth.metres);
  auto label_buf = disc::to_buffer(policy, f.labels);
  const auto depth = disc::depth_view::metres(depth_buf, f.camera.width, f.camera.height);
  const auto masks = disc::frame_masks::from_labels(label_buf, 50, f.camera.width, f.camera.height);
  const disc::frontend_config cfg;
  auto filtered = disc::filter_masks(policy, f.camera, depth, masks);
  const auto pts = disc::backproject_segments(policy, f.camera, depth, f.pose, masks, filtered);
  const auto vox =
      disc::voxelize_segments(policy, pts.points, pts.offsets, {}, {}, {0, 0, 0}, {cfg.voxel_size});
  std::size_t points = pts.size(), voxels = 0;
  disc_bench::timed_loop(
      state, policy, [] {},
      [&] {
        switch (stage) {
          case 0:
            voxels = disc::run_frontend(policy, f.camera, depth, f.pose, masks).voxels.size();
            break;
          case 1:
            filtered = disc::filter_masks(policy, f.camera, depth, masks);
            break;
          case 2:
            points =
                disc::backproject_segments(policy, f.camera, depth, f.pose, masks, filtered).size();
            break;
          case 3:
            (void)disc::compute_normals(policy, f.camera, depth, f.pose);
            break;
          case 4:
            (void)disc::dbscan(policy, vox.centroids, vox.offsets, cfg.dbscan_eps,
                               cfg.dbscan_min_points);
            break;
          default:
            voxels = disc::voxelize_segments(policy, pts.points, pts.offsets, {}, {}, {0, 0, 0},
                                             {cfg.voxel_size})
                         .size();
        }
      });
  static const char* stages[] = {"all",     "stats+filter",   "backproject",
                                 "normals", "dbscan(voxels)", "segment_voxels"};
  state.counters["kept"] = filtered.kept_count;
  state.counters["points"] = static_cast<double>(points);
  if (voxels) state.counters["voxels"] = static_cast<double>(voxels);
  state.SetLabel(std::string(state.range(0) == 0 ? "replica/" : "7scenes/") + stages[stage]);
}

DISC_BENCH_BACKENDS(frontend, [](benchmark::internal::Benchmark* b) {
  for (int d = 0; d < 2; ++d)
    for (int s = 0; s < 6; ++s)
      b->Args({d, s});
  b->Iterations(20);
});

}  // namespace geometry_frontend_bench

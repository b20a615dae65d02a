// The mapper on the real Replica room0 frames, with masks from the geometric segmenter and
// constant features (so only geometry decides): the map's voxel count grows far slower than the
// voxels integrated, and frame 0's largest surface stays one instance to the end.
#include "../support/test_support.hpp"

#include <disc/geometry/depth_segments.hpp>
#include <disc/io/depth_image.hpp>
#include <disc/io/trajectory.hpp>
#include <disc/map/mapper.hpp>
#include <disc/map/query.hpp>
#include <disc/map/voxel_index.hpp>

#include <cstdio>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace map_replica_test {

constexpr std::uint32_t replica_channels = 4, replica_rows = 17, replica_cols = 30;

inline std::string frame_path(int i) {
  char name[64];
  std::snprintf(name, sizeof name, "/replica_room0/results/depth%06d.png", i);
  return std::string(DISC_TEST_DATA_DIR) + name;
}

}  // namespace map_replica_test

TEMPLATE_TEST_CASE("the mapper on Replica room0 keeps surfaces whole", "[map]",
                   DISC_TEST_POLICIES) {
  using namespace map_replica_test;
  const auto policy = disc_test::make_policy<TestType>();
  const auto poses =
      disc::io::read_poses(std::string(DISC_TEST_DATA_DIR) + "/replica_room0/traj.txt");
  disc::mapper_config cfg;
  cfg.frontend.stride = 2;
  cfg.min_observations = 1;
  disc::mapper<TestType> m(policy, cfg, replica_channels, replica_channels);
  // Constant features: every DINO cosine is 1, every CLIP view has the same semantics.
  std::vector<float> grid(replica_rows * replica_cols * replica_channels, 0.0f),
      global(replica_channels, 0.0f);
  for (std::size_t i = 0; i < grid.size(); i += replica_channels)
    grid[i] = 1.0f;
  global[0] = 1.0f;
  auto grid_buf = disc_test::on(policy, grid);
  auto global_buf = disc_test::on(policy, global);
  std::size_t integrated = 0, first_voxels = 0;
  std::vector<disc::vec3f> probe;  // points of frame 0's largest segment
  for (int i = 0; i < 20; ++i) {
    const auto img = disc::io::read_depth_png(frame_path(i), 6553.5f);
    const disc::pinhole_camera cam{600.0f, 600.0f, 599.5f, 339.5f, img.width, img.height};
    auto depth_buf = disc_test::on(policy, img.metres);
    const auto depth = disc::depth_view::metres(depth_buf, cam.width, cam.height);
    const auto seg = disc::depth_segments(policy, cam, depth);
    Eigen::Matrix4f pose;
    for (int k = 0; k < 16; ++k)
      pose(k / 4, k % 4) = poses.at(static_cast<std::size_t>(i))[static_cast<std::size_t>(k)];
    disc::frame_input<float> f;
    f.camera = cam;
    f.depth = depth;
    f.camera_to_world = pose;
    f.masks = disc::frame_masks::from_labels(seg.labels, seg.count, cam.width, cam.height);
    f.dino = {grid_buf,
              {},
              replica_rows,
              replica_cols,
              replica_channels,
              static_cast<std::uint32_t>(cam.height),
              static_cast<std::uint32_t>(cam.width)};
    f.clip = {grid_buf,
              global_buf,
              replica_rows,
              replica_cols,
              replica_channels,
              static_cast<std::uint32_t>(cam.height),
              static_cast<std::uint32_t>(cam.width)};
    const auto st = m.integrate(f);
    REQUIRE(st.segments_used > 3);
    if (i == 0) first_voxels = st.voxels;
    integrated += st.segments_used;
    if (i == 0) {
      // The largest segment's pixels, back-projected (stride 2 like the mapper).
      const auto labels = disc::to_host(policy, seg.labels);
      std::vector<std::size_t> area(seg.count + 1, 0);
      for (auto l : labels)
        ++area[static_cast<std::size_t>(l)];
      std::size_t big = 1;
      for (std::size_t k = 1; k < area.size(); ++k)
        if (area[k] > area[big]) big = k;
      const auto rt = disc::to_rigid_transform(pose, "test");
      for (int v = 0; v < cam.height; v += 8)
        for (int u = 0; u < cam.width; u += 8) {
          const auto p = static_cast<std::size_t>(v * cam.width + u);
          if (labels[p] == static_cast<std::int32_t>(big))
            probe.push_back(rt.apply(
                cam.unproject(static_cast<float>(u), static_cast<float>(v), img.metres[p])));
        }
    }
  }
  // The map grows sub-linearly: 20 overlapping views add little to the first one, and the
  // segments of 20 frames collapse into few instances.
  const std::size_t final_voxels = m.map().voxel_count();
  INFO("voxels after frame 0: " << first_voxels << ", after 20: " << final_voxels << "; "
                                << integrated << " segments integrated into "
                                << m.map().alive_count() << " instances");
  REQUIRE(final_voxels < 2 * first_voxels);
  REQUIRE(m.map().alive_count() * 4 < integrated);
  // Frame 0's largest surface is one instance at the end.
  const disc::voxel_index index(policy, m.map());
  const auto at =
      disc::to_host(policy, disc::instance_at(policy, index, disc_test::on(policy, probe)));
  std::map<std::uint32_t, std::size_t> owners;
  for (auto id : at)
    if (id != disc::instance_record::none) ++owners[id];
  REQUIRE(!owners.empty());
  std::size_t best = 0, total = 0;
  for (const auto& [id, n] : owners) {
    best = std::max(best, n);
    total += n;
  }
  INFO("probe points " << probe.size() << " in " << owners.size() << " instances");
  REQUIRE(best * 10 >= total * 9);  // >= 90 % of the surface in one instance
  REQUIRE(total * 10 >= probe.size() * 8);
  REQUIRE(m.finalize().instances >= 3);
}

// disc::run_frontend on a synthetic frame whose answer is known (a tilted plane, two masks, far
// outlier pixels whose voxels DBSCAN must drop, a mask too small to keep) and on the real
// Replica frame against the stages run one by one, and identical on both backends.
#include "../support/test_support.hpp"

#include <disc/io/depth_image.hpp>
#include <disc/io/trajectory.hpp>
#include <disc/map/frontend.hpp>

#include <cmath>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

namespace map_frontend_test {

constexpr int W = 96, H = 72;
inline disc::pinhole_camera camera() {
  return {80.0f, 80.0f, 47.5f, 35.5f, W, H};
}

inline Eigen::Matrix4f pose() {
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  m.block<3, 3>(0, 0) =
      Eigen::AngleAxisf(0.4f, Eigen::Vector3f(0.2f, 1, 0.1f).normalized()).toRotationMatrix();
  m.block<3, 1>(0, 3) = Eigen::Vector3f(1.5f, -0.5f, 2.0f);
  return m;
}

inline disc::vec3f unit(disc::vec3f a) {
  return a * (1.0f / disc::norm(a));
}

/// A plane 2 m ahead facing the camera, tilted about the y axis; labels: mask 1 the left half,
/// mask 2 the right half, mask 3 a 3-pixel sliver (below min_area); 4 far pixels in mask 1.
struct scene {
  std::vector<float> depth;
  std::vector<std::int32_t> labels;
  disc::vec3f normal_cam;  // plane normal towards the camera, camera frame
};

inline scene make_scene() {
  scene s;
  s.depth.resize(W * H);
  s.labels.assign(W * H, 0);
  const disc::vec3f n = unit(disc::vec3f{0.3f, 0.0f, -1.0f});
  const disc::vec3f x0{0, 0, 2.0f};
  s.normal_cam = n;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const auto i = static_cast<std::size_t>(v * W + u);
      s.depth[i] = disc::dot(n, x0)
                   / disc::dot(n, camera().ray(static_cast<float>(u), static_cast<float>(v)));
      s.labels[i] = u < W / 2 ? 1 : 2;
    }
  for (int k = 0; k < 4; ++k)
    s.depth[static_cast<std::size_t>((10 + 11 * k) * W + 5 + 7 * k)] = 6.0f;
  for (int u = 60; u < 63; ++u)
    s.labels[static_cast<std::size_t>(5 * W + u)] = 3;
  return s;
}

using voxel_set = std::map<std::uint64_t, std::uint32_t>;  // key bits -> count

/// The expected voxels of each segment: the plane points of mask k (outliers excluded).
inline std::vector<voxel_set> expected(const scene& s, float size) {
  std::vector<voxel_set> out(2);
  const auto pose_rt = disc::to_rigid_transform(pose(), "test");
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const auto i = static_cast<std::size_t>(v * W + u);
      const int l = s.labels[i];
      if ((l != 1 && l != 2) || s.depth[i] > 5.0f) continue;
      const disc::vec3f p = pose_rt.apply(
          camera().unproject(static_cast<float>(u), static_cast<float>(v), s.depth[i]));
      disc::voxel_key k;
      REQUIRE(disc::voxel_of(p, size, k) == disc::voxel_status::ok);
      ++out[static_cast<std::size_t>(l - 1)][k.bits];
    }
  return out;
}

template <class P>
struct host_result {
  std::vector<std::uint32_t> offsets, counts;
  std::vector<disc::voxel_key> keys;
  std::vector<disc::vec3f> normals, dirs, centroids;
};

template <class P, class R>
host_result<P> to_host(const P& policy, const R& r) {
  return {disc::to_host(policy, r.voxels.offsets),   disc::to_host(policy, r.voxels.counts),
          disc::to_host(policy, r.voxels.keys),      disc::to_host(policy, r.voxels.normals),
          disc::to_host(policy, r.voxels.view_dirs), disc::to_host(policy, r.voxels.centroids)};
}

}  // namespace map_frontend_test

TEMPLATE_TEST_CASE("run_frontend on a plane with outliers", "[map]", DISC_TEST_POLICIES) {
  using namespace map_frontend_test;
  const auto policy = disc_test::make_policy<TestType>();
  const scene s = make_scene();
  auto depth = disc_test::on(policy, s.depth);
  auto labels = disc_test::on(policy, s.labels);
  const auto masks = disc::frame_masks::from_labels(labels, 3, W, H);
  disc::frontend_config cfg;
  cfg.dbscan_eps = 0.1f;
  cfg.voxel_size = 0.05f;
  const auto r = disc::run_frontend(policy, camera(), disc::depth_view::metres(depth, W, H), pose(),
                                    masks, cfg);
  REQUIRE(r.filtered.kept_count == 2);
  REQUIRE(r.filtered.host_verdicts(policy)[2] == disc::mask_verdict::small_area);
  REQUIRE(r.dropped_segments(policy) == 0);
  const auto h = map_frontend_test::to_host(policy, r);
  const auto want = expected(s, cfg.voxel_size);
  REQUIRE(r.noise_voxels == 4);  // exactly the far pixels' voxels are noise
  const auto pose_rt = disc::to_rigid_transform(pose(), "test");
  const disc::vec3f n_world = pose_rt.rotate(s.normal_cam);
  for (std::size_t seg = 0; seg < 2; ++seg) {
    voxel_set got;
    for (std::uint32_t v = h.offsets[seg]; v < h.offsets[seg + 1]; ++v) {
      got[h.keys[v].bits] = h.counts[v];
      // Border pixels fall back to one-sided differences: on a plane every normal is exact.
      REQUIRE(disc::dot(h.normals[v], n_world) > 0.9999f);
      REQUIRE(disc::dot(h.dirs[v], n_world) < 0.0f);  // the camera sees the plane's front
    }
    REQUIRE(got == want[seg]);
  }
}

TEMPLATE_TEST_CASE("run_frontend on the Replica frame equals its stages", "[map]",
                   DISC_TEST_POLICIES) {
  using namespace map_frontend_test;
  const auto policy = disc_test::make_policy<TestType>();
  const std::string root = DISC_TEST_DATA_DIR;
  const auto img =
      disc::io::read_depth_png(root + "/replica_room0/results/depth000000.png", 6553.5f);
  const disc::pinhole_camera cam{600.0f, 600.0f, 599.5f, 339.5f, img.width, img.height};
  const auto p = disc::io::read_poses(root + "/replica_room0/traj.txt").at(0);
  Eigen::Matrix4f m;
  for (int i = 0; i < 16; ++i)
    m(i / 4, i % 4) = p[static_cast<std::size_t>(i)];
  std::vector<std::int32_t> lab(cam.pixel_count());
  for (std::size_t i = 0; i < lab.size(); ++i)  // a 6 x 4 grid of masks
    lab[i] = static_cast<std::int32_t>(1 + (i % img.width) * 6 / img.width
                                       + 6 * ((i / img.width) * 4 / img.height));
  // The same masks as a binary stack: its elements are (mask, pixel) pairs, counted after the
  // filter's read rather than with it.
  std::vector<std::uint8_t> stack(24 * cam.pixel_count(), 0);
  for (std::size_t i = 0; i < lab.size(); ++i)
    stack[std::size_t(lab[i] - 1) * cam.pixel_count() + i] = 1;
  auto depth_buf = disc_test::on(policy, img.metres);
  auto lab_buf = disc_test::on(policy, lab);
  auto stack_buf = disc_test::on(policy, stack);
  const auto depth = disc::depth_view::metres(depth_buf, cam.width, cam.height);
  for (const bool binary : {false, true}) {
    INFO("binary stack: " << binary);
    const auto masks = binary ? disc::frame_masks::from_binary(stack_buf, 24, cam.width, cam.height)
                              : disc::frame_masks::from_labels(lab_buf, 24, cam.width, cam.height);
    disc::frontend_config cfg;
    cfg.stride = 2;
    const auto r = disc::run_frontend(policy, cam, depth, m, masks, cfg);
    // The same stages by hand.
    const auto f = disc::filter_masks(policy, cam, depth, masks, cfg.filter);
    const auto pts = disc::backproject_segments(policy, cam, depth, m, masks, f, {cfg.stride});
    const auto all = disc::voxelize_segments(policy, pts.points, pts.offsets, {}, {}, {0, 0, 0},
                                             {cfg.voxel_size});
    const auto db =
        disc::dbscan(policy, all.centroids, all.offsets, cfg.dbscan_eps, cfg.dbscan_min_points);
    const auto labels = disc::to_host(policy, db.labels);
    const auto kept = disc::to_host(policy, db.kept_cluster);
    const auto off = disc::to_host(policy, all.offsets);
    const auto all_keys = disc::to_host(policy, all.keys);
    const auto all_counts = disc::to_host(policy, all.counts);
    const auto all_centroids = disc::to_host(policy, all.centroids);
    std::vector<std::uint32_t> want_offsets{0}, want_counts;
    std::vector<std::uint64_t> want_keys;
    std::vector<disc::vec3f> want_centroids;
    for (std::size_t s = 0; s + 1 < off.size(); ++s) {
      for (std::uint32_t i = off[s]; i < off[s + 1]; ++i)
        if (kept[s] >= 0 && labels[i] == kept[s]) {
          want_keys.push_back(all_keys[i].bits);
          want_counts.push_back(all_counts[i]);
          want_centroids.push_back(all_centroids[i]);
        }
      want_offsets.push_back(static_cast<std::uint32_t>(want_keys.size()));
    }
    const auto h = map_frontend_test::to_host(policy, r);
    REQUIRE(r.points.size() == pts.size());
    REQUIRE(r.points.skipped_invalid_depth == pts.skipped_invalid_depth);
    REQUIRE(h.offsets == want_offsets);
    REQUIRE(h.counts == want_counts);
    for (std::size_t i = 0; i < want_keys.size(); ++i) {
      REQUIRE(h.keys[i].bits == want_keys[i]);
      REQUIRE(h.centroids[i] == want_centroids[i]);  // the same sums in the same order
    }
    REQUIRE(r.noise_voxels == all.size() - want_keys.size());
    REQUIRE(h.keys.size() > 1000);
    // Walls and floor dominate the frame: most voxel normals agree with a neighbour's.
    std::size_t zero = 0;
    for (const auto& n : h.normals)
      zero += disc::norm(n) == 0.0f;
    REQUIRE(zero < h.normals.size() / 100);
  }
}

TEMPLATE_TEST_CASE("run_frontend names a segment pixel whose point leaves the voxel key range",
                   "[map]", DISC_TEST_POLICIES) {
  using namespace map_frontend_test;
  const auto policy = disc_test::make_policy<TestType>();
  scene s = make_scene();
  // Pixel 7 of row 3 (mask 1) sees 1e5 m away: 4e6 voxels of 2.5 cm, past 2^20.
  s.depth[3 * W + 7] = 1e5f;
  auto depth = disc_test::on(policy, s.depth);
  auto labels = disc_test::on(policy, s.labels);
  const auto masks = disc::frame_masks::from_labels(labels, 3, W, H);
  disc_test::require_disc_error(
      [&] {
        disc::run_frontend(policy, camera(), disc::depth_view::metres(depth, W, H), pose(), masks);
      },
      "disc::run_frontend: the point of pixel " + std::to_string(3 * W + 7)
          + " lies outside the voxel key range");
  // Outside every mask the same pixel is not back-projected.
  s.labels[3 * W + 7] = 0;
  auto unlabelled = disc_test::on(policy, s.labels);
  const auto r = disc::run_frontend(policy, camera(), disc::depth_view::metres(depth, W, H), pose(),
                                    disc::frame_masks::from_labels(unlabelled, 3, W, H));
  REQUIRE(r.voxels.size() > 0);
}

#if DISC_HAS_CUDA
TEST_CASE("run_frontend gives the same voxels on both backends", "[map][cuda]") {
  using namespace map_frontend_test;
  const scene s = make_scene();
  auto run = [&](const auto& policy) {
    auto depth = disc_test::on(policy, s.depth);
    auto labels = disc_test::on(policy, s.labels);
    const auto masks = disc::frame_masks::from_labels(labels, 3, W, H);
    return map_frontend_test::to_host(
        policy,
        disc::run_frontend(policy, camera(), disc::depth_view::metres(depth, W, H), pose(), masks));
  };
  const auto a = run(disc::host{});
  const auto b = run(disc::cuda{});
  REQUIRE(a.offsets == b.offsets);
  REQUIRE(a.counts == b.counts);
  REQUIRE(a.keys.size() == b.keys.size());
  for (std::size_t i = 0; i < a.keys.size(); ++i) {
    REQUIRE(a.keys[i] == b.keys[i]);
    REQUIRE(disc::dot(a.normals[i], b.normals[i]) > 0.99999f);
  }
}
#endif

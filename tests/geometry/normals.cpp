// disc::compute_normals on planes (exact), a sphere (radial), borders and holes, the real Replica
// frame (a dominant planar direction), and disc::accumulate_voxel_normals against brute force.
#include "../support/test_support.hpp"

#include <disc/geometry.hpp>
#include <disc/io/depth_image.hpp>
#include <disc/io/trajectory.hpp>
#include <disc/voxel.hpp>

#include <cmath>
#include <map>
#include <string>
#include <vector>

namespace geometry_normals_test {

constexpr int W = 64, H = 48;
inline disc::pinhole_camera camera() {
  return {60.0f, 60.0f, 31.5f, 23.5f, W, H};
}

inline disc::vec3f unit(disc::vec3f a) {
  return a * (1.0f / disc::norm(a));
}

/// Depth of the plane through x0 with normal n (camera frame).
inline std::vector<float> plane_depth(disc::vec3f n, disc::vec3f x0) {
  std::vector<float> d(W * H);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u)
      d[static_cast<std::size_t>(v * W + u)] = disc::dot(n, x0) / disc::dot(n, camera().ray(u, v));
  return d;
}

/// Depth of the front of the sphere (c, r); 0 where the ray misses it.
inline std::vector<float> sphere_depth(disc::vec3f c, float r) {
  std::vector<float> d(W * H, 0.0f);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const auto ray = camera().ray(u, v);
      const float a = disc::dot(ray, ray), b = -2 * disc::dot(ray, c), k = disc::dot(c, c) - r * r,
                  disc_ = b * b - 4 * a * k;
      if (disc_ > 0) d[static_cast<std::size_t>(v * W + u)] = (-b - std::sqrt(disc_)) / (2 * a);
    }
  return d;
}

/// The 10-degree (azimuth, elevation) bin of a unit direction.
inline std::pair<int, int> bin_of(disc::vec3f m) {
  const float k = 18 / 3.14159265f;
  return {static_cast<int>(std::floor(std::atan2(m.y, m.x) * k)),
          static_cast<int>(std::floor(std::asin(std::clamp(m.z, -1.0f, 1.0f)) * k))};
}

template <class P>
std::vector<disc::vec3f> normals_of(const P& policy, const std::vector<float>& d) {
  auto depth = disc_test::on(policy, d);
  return disc::to_host(
      policy, disc::compute_normals(policy, camera(), disc::depth_view::metres(depth, W, H)));
}

}  // namespace geometry_normals_test

TEMPLATE_TEST_CASE("normals of planes are exact and face the camera", "[geometry]",
                   DISC_TEST_POLICIES) {
  using namespace geometry_normals_test;
  auto policy = disc_test::make_policy<TestType>();
  for (disc::vec3f n0 :
       {disc::vec3f{0, 0, -1}, unit({0.3f, -0.2f, -1.0f}), unit({-0.5f, 0.4f, -0.8f})}) {
    auto d = plane_depth(n0, {0.0f, 0.0f, 2.0f});
    d[5 * W + 7] = 0.0f;  // a hole: its neighbours fall back to the other side
    auto n = normals_of(policy, d);
    std::size_t bad = 0, none = 0;
    for (int i = 0; i < W * H; ++i) {
      const auto& m = n[static_cast<std::size_t>(i)];
      if (m == disc::vec3f{0, 0, 0}) {
        ++none;
        continue;
      }
      bad += disc::dot(m, n0) < 1.0f - 1e-4f;
      bad += disc::dot(m, camera().ray(i % W, i / W)) >= 0.0f;
    }
    CHECK(bad == 0);
    CHECK(none == 1);  // only the hole itself
  }
}

TEMPLATE_TEST_CASE("normals at a depth step use the pixel's own surface", "[geometry]",
                   DISC_TEST_POLICIES) {
  using namespace geometry_normals_test;
  auto policy = disc_test::make_policy<TestType>();
  // Left of column 30 a tilted plane at about 2 m, right of it a fronto-parallel one at 3 m, and
  // a one-pixel spike: every pixel keeps its own plane's normal, the spike has none.
  const disc::vec3f n0 = unit({0.3f, -0.2f, -1.0f});
  auto near = plane_depth(n0, {0.0f, 0.0f, 2.0f});
  const auto far = plane_depth({0, 0, -1}, {0.0f, 0.0f, 3.0f});
  for (int v = 0; v < H; ++v)
    for (int u = 30; u < W; ++u)
      near[static_cast<std::size_t>(v * W + u)] = far[static_cast<std::size_t>(v * W + u)];
  near[20 * W + 10] = 5.0f;
  const auto n = normals_of(policy, near);
  for (int i = 0; i < W * H; ++i) {
    INFO("pixel " << i % W << ", " << i / W);
    const auto& m = n[static_cast<std::size_t>(i)];
    if (i == 20 * W + 10) {
      CHECK(m == disc::vec3f{0, 0, 0});
      continue;
    }
    const disc::vec3f want = i % W < 30 ? n0 : disc::vec3f{0, 0, -1};
    CHECK(disc::dot(m, want) > 1.0f - 1e-4f);
  }
}

TEMPLATE_TEST_CASE("normals in the world frame and where none exists", "[geometry]",
                   DISC_TEST_POLICIES) {
  using namespace geometry_normals_test;
  auto policy = disc_test::make_policy<TestType>();
  auto d = plane_depth({0, 0, -1}, {0, 0, 2});
  Eigen::Matrix4f pose = Eigen::Matrix4f::Identity();
  pose.topLeftCorner<3, 3>() =
      Eigen::AngleAxisf(0.5f, Eigen::Vector3f(1, 2, 3).normalized()).matrix();
  pose(0, 3) = 4;
  auto depth = disc_test::on(policy, d);
  auto n = disc::to_host(
      policy, disc::compute_normals(policy, camera(), disc::depth_view::metres(depth, W, H), pose));
  const Eigen::Vector3f want = pose.topLeftCorner<3, 3>() * Eigen::Vector3f(0, 0, -1);
  CHECK(n[100].x == Approx(want.x()).margin(1e-5));
  CHECK(n[100].y == Approx(want.y()).margin(1e-5));
  CHECK(n[100].z == Approx(want.z()).margin(1e-5));
  // An isolated valid pixel, and one whose only valid neighbour is horizontal: no normal.
  std::vector<float> sparse(W * H, 0.0f);
  sparse[10 * W + 10] = 1.0f;
  sparse[20 * W + 20] = sparse[20 * W + 21] = 1.0f;
  auto m = normals_of(policy, sparse);
  for (const auto& x : m)
    CHECK(x == disc::vec3f{0, 0, 0});
}

TEMPLATE_TEST_CASE("normals of a sphere are radial", "[geometry]", DISC_TEST_POLICIES) {
  using namespace geometry_normals_test;
  auto policy = disc_test::make_policy<TestType>();
  const disc::vec3f c{0.1f, -0.05f, 3.0f};
  const float r = 1.0f;
  auto d = sphere_depth(c, r);
  auto n = normals_of(policy, d);
  std::size_t checked = 0, bad = 0;
  float worst = 0;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const float z = d[static_cast<std::size_t>(v * W + u)];
      if (z <= 0) continue;
      const auto p = camera().unproject(u, v, z);
      const auto radial = (p - c) * (1.0f / r);
      if (radial.z > -0.8f) continue;  // away from the limb: steep, coarse samples
      ++checked;
      const float ang =
          std::acos(std::min(1.0f, disc::dot(n[static_cast<std::size_t>(v * W + u)], radial))) * 180
          / 3.14159265f;
      worst = std::max(worst, ang);
      bad += ang > 3.0f;
    }
  INFO("checked " << checked << ", worst angle " << worst << " degrees");
  CHECK(checked > 400);
  CHECK(bad == 0);
}

TEMPLATE_TEST_CASE("normals of the Replica frame have a dominant planar direction", "[geometry]",
                   DISC_TEST_POLICIES) {
  using namespace geometry_normals_test;
  auto policy = disc_test::make_policy<TestType>();
  const std::string root = DISC_TEST_DATA_DIR;
  auto img = disc::io::read_depth_png(root + "/replica_room0/results/depth000000.png", 6553.5f);
  const disc::pinhole_camera cam{600.0f, 600.0f, 599.5f, 339.5f, img.width, img.height};
  auto depth = disc_test::on(policy, img.metres);
  auto n = disc::to_host(
      policy,
      disc::compute_normals(policy, cam, disc::depth_view::metres(depth, cam.width, cam.height)));
  // Histogram of directions in 10-degree bins of (azimuth, elevation).
  std::map<std::pair<int, int>, std::size_t> bins;
  std::size_t valid = 0;
  for (const auto& m : n) {
    if (m == disc::vec3f{0, 0, 0}) continue;
    ++valid;
    REQUIRE(std::abs(disc::norm(m) - 1.0f) < 1e-4f);
    ++bins[bin_of(m)];
  }
  std::size_t peak = 0;
  std::pair<int, int> peak_bin{};
  for (auto& [k, c] : bins)
    if (c > peak) peak = c, peak_bin = k;
  // The mean direction of the peak bin (a wall or the floor); most of its normals lie within a
  // few degrees of it, as they should on a planar surface.
  disc::vec3f mean{};
  for (const auto& m : n)
    if (!(m == disc::vec3f{0, 0, 0}) && bin_of(m) == peak_bin) mean = mean + m;
  mean = unit(mean);
  std::size_t near = 0;
  for (const auto& m : n)
    near += disc::dot(m, mean) > std::cos(3.0f * 3.14159265f / 180);
  INFO("valid normals " << valid << ", peak bin " << peak << ", within 3 degrees " << near);
  CHECK(valid > 0.95 * static_cast<double>(cam.pixel_count()));
  CHECK(static_cast<double>(peak) > 0.15 * static_cast<double>(valid));
  CHECK(static_cast<double>(near) > 0.15 * static_cast<double>(valid));
}

TEMPLATE_TEST_CASE("accumulate_voxel_normals against brute force", "[geometry]",
                   DISC_TEST_POLICIES) {
  using namespace geometry_normals_test;
  auto policy = disc_test::make_policy<TestType>();
  const auto n0 = unit({0.3f, -0.2f, -1.0f});
  auto d = plane_depth(n0, {0.0f, 0.0f, 2.0f});
  std::vector<disc::vec3f> pts;
  for (int i = 0; i < W * H; ++i)
    pts.push_back(camera().unproject(i % W, i / W, d[static_cast<std::size_t>(i)]));
  auto depth = disc_test::on(policy, d);
  auto normals = disc::compute_normals(policy, camera(), disc::depth_view::metres(depth, W, H));
  auto points = disc_test::on(policy, pts);
  auto grid = disc::voxelize(policy, points, 0.05f, {true, disc::voxelize_method::automatic});
  const disc::vec3f centre{0.0f, 0.0f, 0.0f};
  auto vn = disc::accumulate_voxel_normals(policy, points, normals, grid.point_voxel, grid.size(),
                                           centre);
  auto hn = disc::to_host(policy, vn.normal);
  auto hv = disc::to_host(policy, vn.view_dir);
  auto hc = disc::to_host(policy, vn.count);
  auto pv = disc::to_host(policy, grid.point_voxel);
  auto counts = disc::to_host(policy, grid.counts);
  std::vector<disc::vec3f> view_sum(grid.size());
  for (std::size_t i = 0; i < pts.size(); ++i)
    view_sum[pv[i]] = view_sum[pv[i]] + unit(pts[i]);
  std::size_t bad = 0;
  for (std::size_t v = 0; v < grid.size(); ++v) {
    bad += hc[v] != counts[v];
    bad += disc::dot(hn[v], n0) < 1.0f - 1e-4f;
    bad += disc::dot(hv[v], unit(view_sum[v])) < 1.0f - 1e-5f;
  }
  CHECK(bad == 0);
  disc_test::require_disc_error(
      [&] {
        disc::accumulate_voxel_normals(policy, points, normals.view().first(3), grid.point_voxel,
                                       grid.size(), centre);
      },
      "disc::accumulate_voxel_normals: points, normals and point_voxel have");
}

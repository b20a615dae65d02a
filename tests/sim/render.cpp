// disc::sim::render: against brute-force nearest hits over all primitives (exact ids and
// depths), analytic cases (a wall at distance d, a sphere, a cylinder), backend parity, errors.
#include "../support/test_support.hpp"

#include <disc/sim.hpp>

#include <cmath>
#include <numbers>
#include <vector>

namespace sim_render_test {

constexpr int W = 64, H = 48;
inline disc::pinhole_camera camera() {
  return {50.0f, 50.0f, 31.5f, 23.5f, W, H};
}

inline disc::sim::scene make(std::uint32_t floors, std::uint32_t rooms, std::uint32_t objects,
                             std::uint64_t seed) {
  disc::sim::scene_config c{floors, rooms, objects, seed};
  return disc::sim::generate_scene(c);
}

/// Camera-to-world at `p` looking along heading theta, pitched down by `pitch` radians.
inline Eigen::Matrix4f look(Eigen::Vector3f p, double theta, double pitch = 0) {
  const Eigen::Vector3f f(static_cast<float>(std::cos(theta) * std::cos(pitch)),
                          static_cast<float>(std::sin(theta) * std::cos(pitch)),
                          static_cast<float>(-std::sin(pitch)));
  const Eigen::Vector3f right = Eigen::Vector3f(0, 0, -1).cross(f).normalized();
  const Eigen::Vector3f down = f.cross(right);
  Eigen::Matrix4f T = Eigen::Matrix4f::Identity();
  T.block<3, 1>(0, 0) = right;
  T.block<3, 1>(0, 1) = down;
  T.block<3, 1>(0, 2) = f;
  T.block<3, 1>(0, 3) = p;
  return T;
}

struct images {
  std::vector<float> depth;
  std::vector<std::uint32_t> instance, class_id;
};

/// Nearest hit over every primitive in scene order (ties to the first), per pixel.
inline images brute_force(const disc::sim::scene& s, const disc::pinhole_camera& cam,
                          const Eigen::Matrix4f& T) {
  const auto pose = disc::to_rigid_transform(T, "test");
  images out{std::vector<float>(cam.pixel_count(), 0),
             std::vector<std::uint32_t>(cam.pixel_count(), 0),
             std::vector<std::uint32_t>(cam.pixel_count(), 0)};
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const auto r = disc::sim::detail::pixel_ray(cam, pose, u, v);
      float best = disc::sim::detail::no_hit;
      std::size_t arg = 0;
      for (std::size_t k = 0; k < s.primitives.size(); ++k) {
        const auto& p = s.primitives[k];
        const float t = disc::sim::detail::hit_primitive(r, p.kind, p.bounds.min, p.bounds.max);
        if (t < best) best = t, arg = k;
      }
      const std::size_t i = static_cast<std::size_t>(v * cam.width + u);
      if (best < disc::sim::detail::no_hit) {
        out.depth[i] = best;
        out.instance[i] = s.primitives[arg].instance;
        out.class_id[i] = s.primitives[arg].class_id;
      }
    }
  return out;
}

template <class P>
images render_host(const P& policy, const disc::sim::render_scene<disc::memory_space_t<P>>& rs,
                   const disc::pinhole_camera& cam, const Eigen::Matrix4f& T) {
  auto f = disc::sim::render(policy, rs, cam, T);
  return {disc::to_host(policy, f.depth), disc::to_host(policy, f.instance),
          disc::to_host(policy, f.class_id)};
}

inline disc::sim::scene single(disc::sim::shape kind, disc::aabb<float> b) {
  disc::sim::scene s;
  s.primitives.push_back({b, 1, disc::sim::class_id::box, kind});
  return s;
}

}  // namespace sim_render_test

TEMPLATE_TEST_CASE("sim render: equals brute force over all primitives", "[sim][render]",
                   DISC_TEST_POLICIES) {
  using namespace sim_render_test;
  const auto policy = disc_test::make_policy<TestType>();
  for (std::uint64_t seed : {1ull, 5ull}) {
    const auto s = make(2, 3, 20, seed);
    const auto rs = disc::sim::make_render_scene(policy, s);
    const auto traj = disc::sim::make_trajectory(s);
    disc::sim::detail::rng r(seed);
    std::vector<Eigen::Matrix4f> poses;
    for (std::size_t k = 0; k < traj.poses.size(); k += traj.poses.size() / 6)
      poses.push_back(traj.poses[k]);
    for (int k = 0; k < 6; ++k) {  // random poses, pitched and rolled views included
      const auto& room = s.rooms[r.below(static_cast<std::uint32_t>(s.rooms.size()))].interior;
      const Eigen::Vector3f p(r.uniform(room.min.x, room.max.x), r.uniform(room.min.y, room.max.y),
                              r.uniform(room.min.z + 0.2f, room.max.z - 0.2f));
      poses.push_back(look(p, r.uniform(-3.1f, 3.1f), r.uniform(-1.2f, 1.2f)));
    }
    poses.push_back(look({-5.0f, -5.0f, 4.0f}, 0.7, 0.3));  // outside the building
    for (const auto& T : poses) {
      const auto want = brute_force(s, camera(), T);
      const auto got = render_host(policy, rs, camera(), T);
      REQUIRE(got.instance == want.instance);
      REQUIRE(got.class_id == want.class_id);
      REQUIRE(got.depth == want.depth);  // the same arithmetic: exact
    }
  }
}

TEMPLATE_TEST_CASE("sim render: analytic wall, sphere and cylinder", "[sim][render]",
                   DISC_TEST_POLICIES) {
  using namespace sim_render_test;
  const auto policy = disc_test::make_policy<TestType>();
  const auto cam = camera();
  const Eigen::Matrix4f T = look({0, 0, 1.2f}, 0);  // facing +x, exact axes
  SECTION("a wall at distance d has depth d everywhere, range d / cos") {
    const float d = 2.75f;
    const auto rs = disc::sim::make_render_scene(
        policy, single(disc::sim::shape::box, {{d, -50, -50}, {d + 0.1f, 50, 50}}));
    const auto img = render_host(policy, rs, cam, T);
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        const std::size_t i = static_cast<std::size_t>(v * W + u);
        REQUIRE(img.depth[i] == d);
        REQUIRE(img.instance[i] == 1);
        const disc::vec3f p =
            cam.unproject(static_cast<float>(u), static_cast<float>(v), img.depth[i]);
        const float cos_angle =
            1.0f / disc::norm(cam.ray(static_cast<float>(u), static_cast<float>(v)));
        REQUIRE(disc::norm(p) == Approx(d / cos_angle).epsilon(1e-6));
      }
  }
  SECTION("a sphere: depth dist - r at the centre, misses outside its silhouette") {
    const float dist = 3.0f, rad = 0.5f;
    const auto rs = disc::sim::make_render_scene(
        policy, single(disc::sim::shape::sphere,
                       {{dist - rad, -rad, 1.2f - rad}, {dist + rad, rad, 1.2f + rad}}));
    const disc::pinhole_camera c{50.0f, 50.0f, 32.0f, 24.0f, W, H};  // a pixel on the axis
    const auto img = render_host(policy, rs, c, T);
    CHECK(img.depth[24 * W + 32] == Approx(dist - rad).margin(1e-5));
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        // Angle of the pixel ray from the axis against the silhouette's half angle asin(r / d).
        const disc::vec3f ray = c.ray(static_cast<float>(u), static_cast<float>(v));
        const double angle = std::acos(1.0 / disc::norm(ray)), half = std::asin(rad / dist);
        const std::size_t i = static_cast<std::size_t>(v * W + u);
        if (angle < half - 1e-3) {
          REQUIRE(img.instance[i] == 1);
          // Depth from the exact line-sphere intersection in double.
          const double a = disc::dot(ray, ray), b = -2.0 * ray.z * dist,
                       k = dist * dist - rad * rad;
          const double t = (-b - std::sqrt(b * b - 4 * a * k)) / (2 * a);
          REQUIRE(img.depth[i] == Approx(t).margin(1e-5));
        } else if (angle > half + 1e-3) {
          REQUIRE(img.instance[i] == 0);
          REQUIRE(img.depth[i] == 0.0f);
        }
      }
  }
  SECTION("a cylinder seen from the side and from above") {
    const float dist = 2.0f, rad = 0.25f;
    const auto rs = disc::sim::make_render_scene(
        policy,
        single(disc::sim::shape::cylinder, {{dist - rad, -rad, 0}, {dist + rad, rad, 1.0f}}));
    const disc::pinhole_camera c{50.0f, 50.0f, 32.0f, 24.0f, W, H};
    auto side = render_host(policy, rs, c, look({0, 0, 0.5f}, 0));
    CHECK(side.depth[24 * W + 32] == Approx(dist - rad).margin(1e-6));
    // The side's depth along the centre row: the circle x = dist - sqrt(r^2 - y^2).
    for (int u = 0; u < W; ++u) {
      const float y = -(static_cast<float>(u) - 32.0f) / 50.0f;  // lateral slope, right = -y
      const double a = 1 + double(y) * y, b = -2.0 * dist, k = dist * dist - rad * rad;
      const double disc_ = b * b - 4 * a * k;
      const std::size_t i = static_cast<std::size_t>(24 * W + u);
      if (disc_ > 1e-3)
        REQUIRE(side.depth[i] == Approx((-b - std::sqrt(disc_)) / (2 * a)).margin(1e-5));
      if (disc_ < -1e-3) REQUIRE(side.instance[i] == 0);
    }
    auto top = render_host(policy, rs, c, look({dist, 0, 3.0f}, 0, std::numbers::pi / 2));
    CHECK(top.depth[24 * W + 32] == Approx(2.0f).margin(1e-6));  // the cap at z = 1
  }
  SECTION("a camera inside a box does not see it; an empty scene is all zeros") {
    const auto rs = disc::sim::make_render_scene(
        policy, single(disc::sim::shape::box, {{-1, -1, 0}, {1, 1, 2}}));
    auto img = render_host(policy, rs, cam, T);
    for (auto id : img.instance)
      REQUIRE(id == 0);
    const auto empty = disc::sim::make_render_scene(policy, disc::sim::scene{});
    img = render_host(policy, empty, cam, T);
    for (float z : img.depth)
      REQUIRE(z == 0.0f);
  }
}

TEMPLATE_TEST_CASE("sim render: identical to the host backend, targets optional", "[sim][render]",
                   DISC_TEST_POLICIES) {
  using namespace sim_render_test;
  const auto policy = disc_test::make_policy<TestType>();
  const auto s = make(2, 4, 30, 11);
  const auto rs = disc::sim::make_render_scene(policy, s);
  const auto hrs = disc::sim::make_render_scene(disc::host{}, s);
  const auto traj = disc::sim::make_trajectory(s);
  const disc::pinhole_camera cam{160.0f, 160.0f, 79.5f, 59.5f, 160, 120};
  for (std::size_t k = 0; k < traj.poses.size(); k += 97) {
    const auto got = render_host(policy, rs, cam, traj.poses[k]);
    const auto want = render_host(disc::host{}, hrs, cam, traj.poses[k]);
    REQUIRE(got.depth == want.depth);
    REQUIRE(got.instance == want.instance);
    REQUIRE(got.class_id == want.class_id);
    // Class ids agree with the scene's instance table.
    for (std::size_t i = 0; i < got.instance.size(); ++i)
      if (got.instance[i] != 0) REQUIRE(s.class_of(got.instance[i]) == got.class_id[i]);
    // Depth only.
    disc::buffer<float, disc::memory_space_t<TestType>> depth(policy, cam.pixel_count());
    disc::sim::render(policy, rs, cam, traj.poses[k], {depth.view(), {}, {}});
    REQUIRE(disc::to_host(policy, depth) == want.depth);
  }
}

TEMPLATE_TEST_CASE("sim render: errors", "[sim][render]", DISC_TEST_POLICIES) {
  using namespace sim_render_test;
  const auto policy = disc_test::make_policy<TestType>();
  const auto s = make(1, 1, 3, 1);
  const auto rs = disc::sim::make_render_scene(policy, s);
  const Eigen::Matrix4f T = look({1, 1, 1.2f}, 0);
  disc::buffer<float, disc::memory_space_t<TestType>> small(policy, 10);
  disc_test::require_disc_error(
      [&] {
        disc::sim::render(policy, rs, camera(), T, {small.view(), {}, {}});
      },
      "disc::sim::render: depth has 10 values but the image has 3072");
  disc::pinhole_camera bad = camera();
  bad.fx = 0;
  disc_test::require_disc_error([&] { (void)disc::sim::render(policy, rs, bad, T); },
                                "focal lengths");
  Eigen::Matrix4f skew = T;
  skew(0, 0) = 2;
  disc_test::require_disc_error([&] { (void)disc::sim::render(policy, rs, camera(), skew); },
                                "not rigid");
  skew = T;
  skew(1, 3) = std::nanf("");
  disc_test::require_disc_error([&] { (void)disc::sim::render(policy, rs, camera(), skew); },
                                "NaN");
  auto broken = [&](disc::sim::shape kind, disc::aabb<float> b, std::uint32_t instance) {
    disc::sim::scene x;
    x.primitives.push_back({b, instance, 1, kind});
    return x;
  };
  disc_test::require_disc_error(
      [&] {
        (void)disc::sim::make_render_scene(
            policy, broken(disc::sim::shape::box, {{0, 0, 0}, {1, 1, 1}}, 0));
      },
      "instance id 0");
  disc_test::require_disc_error(
      [&] {
        (void)disc::sim::make_render_scene(
            policy, broken(disc::sim::shape::cylinder, {{0, 0, 0}, {1, 2, 1}}, 1));
      },
      "square footprint");
  disc_test::require_disc_error(
      [&] {
        (void)disc::sim::make_render_scene(
            policy, broken(disc::sim::shape::sphere, {{0, 0, 0}, {1, 1, 2}}, 1));
      },
      "not a cube");
  disc_test::require_disc_error(
      [&] {
        (void)disc::sim::make_render_scene(
            policy, broken(disc::sim::shape::box, {{0, 0, 0}, {-1, 1, 1}}, 1));
      },
      "min > max");
  disc_test::require_disc_error(
      [&] {
        (void)disc::sim::make_render_scene(
            policy, broken(disc::sim::shape::box, {{0, 0, std::nanf("")}, {1, 1, 1}}, 1));
      },
      "non-finite");
#if DISC_HAS_CUDA
  if constexpr (disc::is_cuda_policy_v<TestType>) {
    std::vector<float> host_depth(camera().pixel_count());
    disc_test::require_disc_error(
        [&] {
          disc::sim::render(policy, rs, camera(), T, {disc::view<float>(host_depth), {}, {}});
        },
        "host memory");
  }
#endif
}

TEST_CASE("sim trace: a corrupt tree ends the traversal as lost, never loops", "[sim][render]") {
  namespace d = disc::sim::detail;
  const d::ray r = d::make_ray({0, 0, 0}, {1, 0, 0});
  d::render_primitive prim{{2, -1, -1}, {3, 1, 1}, 1, 1, 0, 0};
  d::bvh_node n;
  n.lo[0] = n.lo[1] = {-10, -10, -10};
  n.hi[0] = n.hi[1] = {10, 10, 10};
  SECTION("a sound one-leaf tree hits") {
    n.child[0] = d::leaf_flag;  // first 0, count 1
    const d::hit h = d::trace(r, &n, &prim, 1);
    CHECK_FALSE(h.lost);
    CHECK(h.prim == 0);
    CHECK(h.t == 2.0f);
  }
  SECTION("a node that is its own child") {
    n.child[0] = 0;
    const d::hit h = d::trace(r, &n, &prim, 1);
    CHECK(h.lost);
    CHECK(h.prim == d::no_child);
  }
  SECTION("a child index past the tree") {
    n.child[0] = 7;
    CHECK(d::trace(r, &n, &prim, 1).lost);
  }
  SECTION("two nodes pointing at each other") {
    d::bvh_node two[2] = {n, n};
    two[0].child[0] = 1;
    two[0].child[1] = 1;
    two[1].child[0] = 0;
    two[1].child[1] = 0;
    CHECK(d::trace(r, two, &prim, 2).lost);
  }
}

// disc::sim::make_trajectory: discrete actions (15-degree turns, 0.25 m steps, 1.2 m sensor
// height), every pose in free space, every room and viewpoint visited, objects seen repeatedly.
#include "../support/test_support.hpp"

#include <disc/sim.hpp>

#include <cmath>
#include <numbers>
#include <set>
#include <vector>

namespace sim_trajectory_test {

inline disc::sim::scene make(std::uint32_t floors, std::uint32_t rooms, std::uint32_t objects,
                             std::uint64_t seed) {
  disc::sim::scene_config c{floors, rooms, objects, seed};
  return disc::sim::generate_scene(c);
}

/// Distance from p to box b (0 inside).
inline float distance(const disc::aabb<float>& b, Eigen::Vector3f p) {
  const float dx = std::max({b.min.x - p.x(), 0.0f, p.x() - b.max.x});
  const float dy = std::max({b.min.y - p.y(), 0.0f, p.y() - b.max.y});
  const float dz = std::max({b.min.z - p.z(), 0.0f, p.z() - b.max.z});
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

inline double heading(const Eigen::Matrix4f& T) {
  return std::atan2(T(1, 2), T(0, 2));
}

inline void check_trajectory(const disc::sim::scene& s, const disc::sim::trajectory& t) {
  REQUIRE(t.poses.size() == t.room.size());
  REQUIRE(t.poses.size() > 1);
  const double turn = 15.0 * std::numbers::pi / 180.0;
  std::vector<std::size_t> per_room(s.rooms.size(), 0);
  std::size_t turns = 0, steps = 0;
  for (std::size_t k = 0; k < t.poses.size(); ++k) {
    const Eigen::Matrix4f& T = t.poses[k];
    (void)disc::to_rigid_transform(T, "test", 1e-5f);
    REQUIRE(T(2, 2) == 0.0f);  // looking horizontally
    const double h = heading(T) / turn;
    REQUIRE(std::abs(h - std::round(h)) < 1e-4);  // a whole number of turns
    const Eigen::Vector3f p = T.block<3, 1>(0, 3);
    float clearance = 1e9f;
    for (const auto& q : s.primitives)
      clearance = std::min(clearance, distance(q.bounds, p));
    INFO("pose " << k << " at " << p.transpose());
    REQUIRE(clearance >= 0.15f);
    // Sensor height above the surface under the camera: a floor or a stair step.
    const auto& room = s.rooms[t.room[k]];
    float surface = room.interior.min.z;
    for (const auto& f : s.flights)
      if (p.x() >= f.x_start && p.x() < f.footprint.max.x && p.y() >= f.y_min && p.y() <= f.y_max
          && (t.room[k] == f.lower_room))
        surface = f.surface_at(p.x());
    REQUIRE(p.z() == Approx(surface + 1.2f).margin(1e-5));
    if (disc::sim::detail::footprint(room.interior).contains({p.x(), p.y()})) ++per_room[t.room[k]];
    if (k == 0) continue;
    const Eigen::Vector3f q = t.poses[k - 1].block<3, 1>(0, 3);
    const double dh = std::remainder(heading(T) - heading(t.poses[k - 1]), 2 * std::numbers::pi);
    const float moved = (p - q).head<2>().norm();
    if (moved == 0.0f) {  // a turn of exactly one step
      REQUIRE(std::abs(std::abs(dh) - turn) < 1e-5);
      ++turns;
    } else {  // a step forward of at most 0.25 m without turning
      REQUIRE(std::abs(dh) < 1e-6);
      REQUIRE(moved <= 0.25f + 1e-5f);
      ++steps;
    }
  }
  for (std::size_t r = 0; r < s.rooms.size(); ++r) {
    INFO("room " << r);
    CHECK(per_room[r] >= 48);  // two full look-arounds at least
  }
  CHECK(turns > 0);
  CHECK(steps > 0);
}

}  // namespace sim_trajectory_test

TEST_CASE("sim trajectory: discrete actions in free space, every room visited",
          "[sim][trajectory]") {
  using namespace sim_trajectory_test;
  struct cfg {
    std::uint32_t floors, rooms, objects;
  };
  for (const cfg& c : {cfg{1, 1, 10}, cfg{2, 3, 20}, cfg{3, 2, 25}, cfg{2, 6, 30}})
    for (std::uint64_t seed : {1ull, 17ull}) {
      INFO("floors " << c.floors << " rooms " << c.rooms << " seed " << seed);
      const auto s = make(c.floors, c.rooms, c.objects, seed);
      const auto t = disc::sim::make_trajectory(s);
      check_trajectory(s, t);
      // Both viewpoints of every room are stood on.
      for (const auto& room : s.rooms)
        for (const auto& v : disc::sim::detail::viewpoints(room)) {
          bool found = false;
          for (const auto& T : t.poses)
            found = found
                    || (T(0, 3) == v.x && T(1, 3) == v.y
                        && std::abs(T(2, 3) - room.interior.min.z - 1.2f) < 1e-5f);
          CHECK(found);
        }
    }
}

TEST_CASE("sim trajectory: the demo-sized building", "[sim][trajectory]") {
  using namespace sim_trajectory_test;
  const auto s = make(2, 10, 25, 1);
  const auto t = disc::sim::make_trajectory(s);
  check_trajectory(s, t);
  CHECK(t.poses.size() >= 2000);
  std::set<std::uint32_t> floors;
  for (auto r : t.room)
    floors.insert(s.rooms[r].floor);
  CHECK(floors.size() == 2);
}

TEST_CASE("sim trajectory: most objects are seen several times", "[sim][trajectory]") {
  using namespace sim_trajectory_test;
  const auto s = make(1, 4, 20, 2);
  const auto t = disc::sim::make_trajectory(s);
  const disc::host policy(1);
  const auto rs = disc::sim::make_render_scene(policy, s);
  const disc::pinhole_camera cam{40.0f, 40.0f, 31.5f, 23.5f, 64, 48};
  std::vector<std::size_t> frames(s.instances.size() + 1, 0);
  for (const auto& T : t.poses) {
    const auto f = disc::sim::render(policy, rs, cam, T);
    std::vector<bool> here(frames.size(), false);
    for (auto id : f.instance.view())
      here[id] = true;
    for (std::size_t i = 0; i < here.size(); ++i)
      frames[i] += here[i];
  }
  std::size_t three = 0;
  const auto ids = s.object_ids();
  for (auto id : ids)
    three += frames[id] >= 3;
  CHECK(three >= ids.size() * 95 / 100);
}

TEST_CASE("sim trajectory: settings and errors", "[sim][trajectory]") {
  using namespace sim_trajectory_test;
  const auto s = make(1, 2, 5, 1);
  disc::sim::trajectory_config c;
  c.look_around = false;
  const auto short_t = disc::sim::make_trajectory(s, c);
  const auto full = disc::sim::make_trajectory(s);
  CHECK(short_t.poses.size() + 4 * 24 <= full.poses.size());
  c = {};
  c.turn_degrees = 30;
  c.sensor_height = 1.5f;
  const auto coarse = disc::sim::make_trajectory(s, c);
  for (const auto& T : coarse.poses)
    REQUIRE(T(2, 3) == Approx(1.5f));
  c = {};
  c.step = 0;
  disc_test::require_disc_error([&] { (void)disc::sim::make_trajectory(s, c); },
                                "step must be in (0, 1]");
  c = {};
  c.turn_degrees = 7;
  disc_test::require_disc_error([&] { (void)disc::sim::make_trajectory(s, c); },
                                "turn_degrees must divide 360");
  c = {};
  c.sensor_height = 2.6f;
  disc_test::require_disc_error([&] { (void)disc::sim::make_trajectory(s, c); }, "sensor_height");
}

// disc::sim::make_trajectory: a camera path that explores every room of a synthetic scene
// through its doors and climbs the stairs, with the discrete actions of the paper's dataset
// (sensor height 1.2 m, forward steps of 0.25 m, turns of 15 degrees).
#pragma once

#include <disc/core/error.hpp>
#include <disc/sim/detail/walker.hpp>
#include <disc/sim/scene_types.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace disc::sim {

struct trajectory_config {
  float step = 0.25f;          ///< forward step, metres, in (0, 1]
  float turn_degrees = 15.0f;  ///< turn step; 360 / turn_degrees must be a whole number
  float sensor_height = 1.2f;  ///< above the floor (or stair step) under the camera
  bool look_around = true;     ///< a full turn at each of a room's two viewpoints
};

struct trajectory {
  std::vector<Eigen::Matrix4f> poses;  ///< camera-to-world, OpenCV axes, looking horizontally
  std::vector<std::uint32_t> room;     ///< per pose: the room under the camera (doorways and
                                       ///< stairs: the room last entered)
};

namespace detail {

/// Rooms of floor f in depth-first order over the doors, from `start`.
inline std::vector<std::uint32_t> room_order(const scene& s, std::uint32_t start) {
  std::vector<std::vector<std::uint32_t>> adj(s.rooms.size());
  for (const door& d : s.doors)
    adj[d.room_a].push_back(d.room_b), adj[d.room_b].push_back(d.room_a);
  for (auto& a : adj)
    std::sort(a.begin(), a.end());
  std::vector<std::uint32_t> order, stack{start};
  std::vector<bool> seen(s.rooms.size(), false);
  while (!stack.empty()) {
    const std::uint32_t r = stack.back();
    stack.pop_back();
    if (seen[r]) continue;
    seen[r] = true;
    order.push_back(r);
    for (auto it = adj[r].rbegin(); it != adj[r].rend(); ++it)
      if (!seen[*it]) stack.push_back(*it);
  }
  return order;
}

inline std::vector<std::uint32_t> rooms_of_poses(const scene& s,
                                                 const std::vector<Eigen::Matrix4f>& poses,
                                                 float height) {
  std::vector<std::uint32_t> out;
  std::uint32_t last = 0;
  for (const auto& T : poses) {
    const float x = T(0, 3), y = T(1, 3), z = T(2, 3) - height;
    const auto f =
        static_cast<std::uint32_t>(std::max(0.0f, std::floor((z + 0.01f) / s.story_height)));
    for (std::uint32_t k = 0; k < s.config.rooms_per_floor; ++k) {
      const std::uint32_t id = f * s.config.rooms_per_floor + k;
      if (id < s.rooms.size() && footprint(s.rooms[id].interior).contains({x, y})) last = id;
    }
    out.push_back(last);
  }
  return out;
}

}  // namespace detail

/// Explores the scene floor by floor: from room 0 (or where the stairs arrive), the rooms of the
/// floor in depth-first order over the doors; in each room the camera walks to its two
/// viewpoints (1/3 and 2/3 along the room's long axis) and turns a full circle at each; then it
/// walks to the stairs and climbs them. Between viewpoints a greedy follower walks the shortest
/// path on a 0.1 m grid of cells at least 0.25 m from every object, wall and stair, turning in
/// whole turn steps (one pose each) and stepping forward (one pose each; a step may be shorter
/// to land on a viewpoint). Throws disc::error for invalid settings.
inline trajectory make_trajectory(const scene& s, const trajectory_config& config = {}) {
  constexpr const char* where = "disc::sim::make_trajectory";
  require(std::isfinite(config.step) && config.step > 0 && config.step <= 1, where,
          "step must be in (0, 1] metres, got " + std::to_string(config.step));
  const float turns = 360.0f / config.turn_degrees;
  require(std::isfinite(turns) && config.turn_degrees > 0 && config.turn_degrees <= 180
              && std::abs(turns - std::round(turns)) < 1e-3f,
          where, "turn_degrees must divide 360, got " + std::to_string(config.turn_degrees));
  require(std::isfinite(config.sensor_height) && config.sensor_height >= 0.3f
              && config.sensor_height <= s.wall_height - 0.3f,
          where, "sensor_height must be in [0.3, wall height - 0.3] metres");
  require(!s.rooms.empty(), where, "the scene has no rooms");
  const auto plans = detail::plan_rooms(s);
  trajectory out;
  detail::walker w({config.step, static_cast<int>(std::lround(turns)), config.sensor_height},
                   out.poses);
  std::uint32_t start = 0;
  w.start(detail::viewpoints(s.rooms[0])[0], s.rooms[0].interior.min.z);
  for (std::uint32_t f = 0; f < s.config.floors; ++f) {
    const detail::occupancy_grid g = detail::floor_grid(s, plans, f);
    for (std::uint32_t r : detail::room_order(s, start))
      for (const detail::point2& v : detail::viewpoints(s.rooms[r])) {
        w.walk_to(g, v, ("room " + std::to_string(r)).c_str());
        if (config.look_around) w.look_around();
      }
    if (f + 1 < s.config.floors) {
      const stairs& st = s.flights[f];
      w.walk_to(g, detail::stair_approach(st), "the stairs");
      w.climb(st);
      start = st.upper_room;
    }
  }
  out.room = detail::rooms_of_poses(s, out.poses, config.sensor_height);
  return out;
}

}  // namespace disc::sim

// The exploring agent behind disc::sim::make_trajectory: discrete actions (turn by a fixed angle,
// step forward a fixed length), a greedy follower on shortest grid paths, look-arounds and stair
// climbs. Headings are whole multiples of the turn angle.
#pragma once

#include <disc/core/error.hpp>
#include <disc/sim/detail/grid.hpp>
#include <disc/sim/detail/structure.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

namespace disc::sim::detail {

/// The walkable cells of floor f: room interiors and door passages, minus objects and the
/// stairs or stair holes, every obstacle inflated by the walking radius.
inline occupancy_grid floor_grid(const scene& s, const std::vector<room_plan>& plans,
                                 std::uint32_t f) {
  const float r = walk_radius, t2 = 0.5f * s.wall_thickness;
  rect area{1e30f, 1e30f, -1e30f, -1e30f};
  for (const room& rm : s.rooms) {
    area.x0 = std::min(area.x0, rm.interior.min.x - 1),
    area.y0 = std::min(area.y0, rm.interior.min.y - 1);
    area.x1 = std::max(area.x1, rm.interior.max.x + 1),
    area.y1 = std::max(area.y1, rm.interior.max.y + 1);
  }
  occupancy_grid g(area, 0.1f);
  for (const room& rm : s.rooms)
    if (rm.floor == f) g.set(footprint(rm.interior).inflated(-r), true);
  for (const door& d : s.doors) {
    if (s.rooms[d.room_a].floor != f) continue;
    rect p = footprint(d.opening);
    if (d.normal_axis == 0)
      p = {p.x0 - t2 - r, p.y0 + r, p.x1 + t2 + r, p.y1 - r};
    else
      p = {p.x0 + r, p.y0 - t2 - r, p.x1 - r, p.y1 + t2 + r};
    g.set(p, true);
  }
  for (const instance_info& in : s.instances)
    if (!is_structural(in.class_id) && s.rooms[in.room].floor == f)
      g.set(footprint(in.bounds).inflated(r), false);
  for (std::size_t k = 0; k < s.rooms.size(); ++k)
    if (s.rooms[k].floor == f)
      for (const rect& b : plans[k].blocked)
        g.set(b.inflated(r), false);
  return g;
}

/// A camera-to-world pose at (x, y, z) looking horizontally along heading `theta` (radians from
/// +x towards +y), OpenCV camera axes: x right, y down, z forward.
inline Eigen::Matrix4f heading_pose(float x, float y, float z, double theta) {
  const float c = static_cast<float>(std::cos(theta)), s = static_cast<float>(std::sin(theta));
  Eigen::Matrix4f T = Eigen::Matrix4f::Identity();
  T.col(0).head<3>() = Eigen::Vector3f(s, -c, 0);  // right = down x forward
  T.col(1).head<3>() = Eigen::Vector3f(0, 0, -1);
  T.col(2).head<3>() = Eigen::Vector3f(c, s, 0);
  T.col(3).head<3>() = Eigen::Vector3f(x, y, z);
  return T;
}

struct walker_settings {
  float step = 0.25f;
  int turns_per_circle = 24;  ///< 360 / turn angle
  float height = 1.2f;
};

class walker {
 public:
  walker(const walker_settings& w, std::vector<Eigen::Matrix4f>& poses) : w_(w), poses_(poses) {}

  void start(point2 p, float floor_z) {
    pos_ = p, z_ = floor_z;
    emit();
  }
  [[nodiscard]] point2 position() const { return pos_; }

  /// Turns to the heading nearest `theta` in whole turn steps, one pose per step.
  void turn_to(double theta) {
    const int target = quantise(theta);
    int d = ((target - heading_) % w_.turns_per_circle + w_.turns_per_circle) % w_.turns_per_circle;
    if (d > w_.turns_per_circle / 2) d -= w_.turns_per_circle;
    while (d != 0) {
      heading_ += d > 0 ? 1 : -1;
      d += d > 0 ? -1 : 1;
      emit();
    }
  }
  /// A full turn in place.
  void look_around() {
    for (int k = 0; k < w_.turns_per_circle; ++k)
      ++heading_, emit();
  }
  /// Greedy follower along the shortest path of `g` to `goal`; the last step lands on it exactly.
  void walk_to(const occupancy_grid& g, point2 goal, const char* what) {
    std::vector<point2> path = g.path(pos_, goal);
    require(!path.empty(), "disc::sim::make_trajectory",
            std::string("no walkable path to ") + what);
    path.push_back(goal);
    std::size_t idx = 0;
    for (int guard = 0; guard < 100000; ++guard) {
      if (distance(pos_, goal) < 1e-4f) return;
      // The farthest path point in sight (scanning at most 60 cells ahead).
      std::size_t best = idx;
      for (std::size_t j = idx; j < path.size() && j < idx + 60; ++j)
        if (g.line_free(pos_, path[j])) best = j;
      idx = best;
      const point2 target = path[idx];
      const float dist = distance(pos_, target);
      if (dist < 1e-4f) {
        ++idx;
        continue;
      }
      const double dir = std::atan2(target.y - pos_.y, target.x - pos_.x);
      turn_to(dir);
      const float len = std::min(w_.step, dist);
      point2 next{pos_.x + len * static_cast<float>(std::cos(theta())),
                  pos_.y + len * static_cast<float>(std::sin(theta()))};
      // Exactly onto the goal at the end, and straight at the target where the quantised
      // heading would leave free space.
      if ((idx + 1 == path.size() && dist <= w_.step) || !g.line_free(pos_, next))
        next = step_towards(target, len);
      pos_ = next;
      emit();
    }
    throw error("disc::sim::make_trajectory",
                std::string("walking to ") + what + " did not converge");
  }
  /// Climbs a flight along +x from its approach point to its exit (upper floor).
  void climb(const stairs& st) {
    turn_to(0.0);
    const point2 exit = stair_exit(st);
    const float x_end = st.x_start + static_cast<float>(st.step_count) * st.tread;
    while (pos_.x < exit.x) {
      pos_.x = std::min(exit.x, pos_.x + w_.step);
      z_ = pos_.x >= x_end ? st.z_base + st.rise * static_cast<float>(st.step_count)
                           : st.surface_at(pos_.x);
      emit();
    }
  }

 private:
  static float distance(point2 a, point2 b) { return std::hypot(b.x - a.x, b.y - a.y); }
  point2 step_towards(point2 t, float len) const {
    const float d = distance(pos_, t);
    return {pos_.x + (t.x - pos_.x) * (len / d), pos_.y + (t.y - pos_.y) * (len / d)};
  }
  int quantise(double theta) const {
    return static_cast<int>(std::lround(theta / (2 * std::numbers::pi) * w_.turns_per_circle));
  }
  [[nodiscard]] double theta() const {
    return 2 * std::numbers::pi * heading_ / w_.turns_per_circle;
  }
  void emit() {
    heading_ = (heading_ % w_.turns_per_circle + w_.turns_per_circle) % w_.turns_per_circle;
    poses_.push_back(heading_pose(pos_.x, pos_.y, z_ + w_.height, theta()));
  }

  walker_settings w_;
  std::vector<Eigen::Matrix4f>& poses_;
  point2 pos_;
  float z_ = 0;
  int heading_ = 0;
};

}  // namespace disc::sim::detail

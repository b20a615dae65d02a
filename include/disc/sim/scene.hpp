// disc::sim::generate_scene: a seeded, procedural multi-story building of rooms with walls,
// doors and stairs, furnished with objects of 32 classes placed without interpenetration.
#pragma once

#include <disc/core/error.hpp>
#include <disc/sim/classes.hpp>
#include <disc/sim/detail/placement.hpp>
#include <disc/sim/detail/structure.hpp>
#include <disc/sim/scene_types.hpp>

#include <cmath>
#include <string>
#include <vector>

namespace disc::sim {

/// Generates a building of `config.floors` stories of `config.rooms_per_floor` rooms each (a
/// near-square grid filled row by row; rooms 6-8 m by 4.5-6.5 m; 2.7 m walls 0.1 m thick with
/// 1 m x 2.1 m door gaps; a 12-step flight between consecutive floors) and tries to place
/// `config.objects_per_room` objects in every room (a crowded room may get fewer). The result
/// depends only on the config (the generator is portable, not std::mt19937 distributions).
/// Throws disc::error for zero floors or rooms, or more than 64 floors, 1024 rooms per floor or
/// 1000 objects per room.
inline scene generate_scene(const scene_config& config) {
  constexpr const char* where = "disc::sim::generate_scene";
  require(config.floors >= 1 && config.floors <= 64, where,
          "floors must be in [1, 64], got " + std::to_string(config.floors));
  require(config.rooms_per_floor >= 1 && config.rooms_per_floor <= 1024, where,
          "rooms_per_floor must be in [1, 1024], got " + std::to_string(config.rooms_per_floor));
  require(config.objects_per_room <= 1000, where,
          "objects_per_room must be at most 1000, got " + std::to_string(config.objects_per_room));
  detail::rng r(config.seed);
  scene s;
  s.config = config;
  detail::grid_layout g;
  g.rooms = static_cast<int>(config.rooms_per_floor);
  g.cols = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(g.rooms))));
  g.rows = (g.rooms + g.cols - 1) / g.cols;
  g.xs.push_back(0);
  for (int i = 0; i < g.cols; ++i)
    g.xs.push_back(g.xs.back() + r.uniform(6.0f, 8.0f));
  g.ys.push_back(0);
  for (int j = 0; j < g.rows; ++j)
    g.ys.push_back(g.ys.back() + r.uniform(4.5f, 6.5f));
  const auto stair_plans = detail::plan_stairs(g, static_cast<int>(config.floors), r);
  std::vector<std::vector<detail::door_plan>> door_plans;
  for (std::uint32_t f = 0; f < config.floors; ++f) {
    std::vector<detail::grid_edge> blocked;
    if (f < stair_plans.size()) blocked.push_back(stair_plans[f].blocked_edge(g));
    if (f > 0) blocked.push_back(stair_plans[f - 1].blocked_edge(g));
    door_plans.push_back(detail::plan_doors(g, blocked, r));
  }
  detail::build_structure(s, g, stair_plans, door_plans);
  const auto plans = detail::plan_rooms(s);
  for (std::uint32_t room = 0; room < s.rooms.size(); ++room) {
    detail::rng room_rng(detail::hash4(config.seed, room, 0x0b1ec7, 0));
    detail::room_placer placer(s, room, plans[room]);
    for (std::uint32_t k = 0; k < config.objects_per_room; ++k)
      (void)placer.place_one(room_rng);
  }
  return s;
}

}  // namespace disc::sim

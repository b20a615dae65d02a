// Emits the building's instances (floors, ceilings, walls with door gaps, doors, stairs) into a
// scene, and the per-room plans the object placement and the trajectory share: the zones kept
// free of objects, the static obstacles and the anchor points that must stay mutually reachable.
#pragma once

#include <disc/sim/detail/building.hpp>

#include <algorithm>
#include <vector>

namespace disc::sim::detail {

inline constexpr float walk_radius = 0.25f;  ///< clearance of the camera from every obstacle

struct room_plan {
  std::vector<rect> reserved;   ///< no object footprint may overlap these
  std::vector<rect> blocked;    ///< static obstacles on the floor (stairs, stair holes)
  std::vector<point2> anchors;  ///< door approaches, viewpoints, stair ends
};

inline rect footprint(const aabb<float>& b) {
  return {b.min.x, b.min.y, b.max.x, b.max.y};
}

/// The look-around points of a room: 1/3 and 2/3 along its longer axis, on the centre line.
inline std::vector<point2> viewpoints(const room& rm) {
  const auto& b = rm.interior;
  const float cx = 0.5f * (b.min.x + b.max.x), cy = 0.5f * (b.min.y + b.max.y);
  if (b.max.x - b.min.x >= b.max.y - b.min.y) {
    const float l = b.max.x - b.min.x;
    return {{b.min.x + l / 3, cy}, {b.min.x + 2 * l / 3, cy}};
  }
  const float l = b.max.y - b.min.y;
  return {{cx, b.min.y + l / 3}, {cx, b.min.y + 2 * l / 3}};
}

/// Where the camera stands before the first step, and after the last one (upper floor).
inline point2 stair_approach(const stairs& st) {
  return {st.x_start - 0.5f * stair_lead, 0.5f * (st.y_min + st.y_max)};
}
inline point2 stair_exit(const stairs& st) {
  return {st.x_start + static_cast<float>(st.step_count) * st.tread + 0.6f,
          0.5f * (st.y_min + st.y_max)};
}

/// The flight of floor f in its room (interior of the lower room), before ids are assigned.
inline stairs make_flight(const scene& s, const stair_plan& p, std::uint32_t f, std::uint32_t R) {
  stairs st;
  st.lower_room = f * R + static_cast<std::uint32_t>(p.cell);
  st.upper_room = st.lower_room + R;
  const auto& in = s.rooms[st.lower_room].interior;
  st.x_start = in.min.x + stair_lead;
  st.y_min = p.side == 0 ? in.min.y : in.max.y - stair_width;
  st.y_max = p.side == 0 ? in.min.y + stair_width : in.max.y;
  st.z_base = in.min.z;
  st.tread = stair_tread;
  st.step_count = stair_steps;
  st.rise = s.story_height / static_cast<float>(stair_steps);
  st.footprint = {{st.x_start, st.y_min, st.z_base},
                  {st.x_start + static_cast<float>(stair_steps) * stair_tread, st.y_max,
                   st.z_base + s.story_height}};
  return st;
}

/// Emits the building floor by floor: slabs, walls with their doors, the flight up.
class structure_emitter {
 public:
  structure_emitter(scene& s, const grid_layout& g, const std::vector<stair_plan>& stair_plans,
                    const std::vector<std::vector<door_plan>>& door_plans)
      : s_(s), g_(g), doors_(door_plans), b_{s} {
    add_rooms();
    for (std::uint32_t f = 0; f + 1 < s.config.floors; ++f)
      flights_.push_back(make_flight(s, stair_plans[f], f, s.config.rooms_per_floor));
  }

  void emit() {
    for (std::uint32_t f = 0; f < s_.config.floors; ++f) {
      slabs(f);
      horizontal_walls(f);
      vertical_walls(f);
      if (f + 1 < s_.config.floors) flight(f);
    }
  }

 private:
  [[nodiscard]] float level(std::uint32_t f) const {
    return static_cast<float>(f) * s_.story_height;
  }
  [[nodiscard]] float half_wall() const { return 0.5f * s_.wall_thickness; }
  [[nodiscard]] std::uint32_t room_at(std::uint32_t f, int i, int j) const {
    return f * s_.config.rooms_per_floor + static_cast<std::uint32_t>(j * g_.cols + i);
  }
  [[nodiscard]] const door_plan* door_of(std::uint32_t f, const grid_edge& e) const {
    for (const auto& d : doors_[f])
      if (d.edge == e) return &d;
    return nullptr;
  }

  void add_rooms() {
    const float t2 = half_wall();
    for (std::uint32_t f = 0; f < s_.config.floors; ++f)
      for (std::uint32_t c = 0; c < s_.config.rooms_per_floor; ++c) {
        const auto i = static_cast<std::size_t>(c % static_cast<std::uint32_t>(g_.cols));
        const auto j = static_cast<std::size_t>(c / static_cast<std::uint32_t>(g_.cols));
        room rm;
        rm.floor = f;
        rm.cell_x = static_cast<std::uint32_t>(i);
        rm.cell_y = static_cast<std::uint32_t>(j);
        rm.interior = {{g_.xs[i] + t2, g_.ys[j] + t2, level(f)},
                       {g_.xs[i + 1] - t2, g_.ys[j + 1] - t2, level(f) + s_.wall_height}};
        s_.rooms.push_back(rm);
      }
  }

  /// Each room's floor and ceiling box, with the hole of a flight arriving or leaving.
  void slabs(std::uint32_t f) {
    const std::uint32_t R = s_.config.rooms_per_floor;
    for (std::uint32_t c = 0; c < R; ++c) {
      room& rm = s_.rooms[f * R + c];
      const rect cell{g_.xs[rm.cell_x], g_.ys[rm.cell_y], g_.xs[rm.cell_x + 1],
                      g_.ys[rm.cell_y + 1]};
      rect below_hole, above_hole;
      const rect* below = nullptr;
      const rect* above = nullptr;
      if (f > 0 && flights_[f - 1].upper_room == f * R + c)
        below_hole = footprint(flights_[f - 1].footprint), below = &below_hole;
      if (f + 1 < s_.config.floors && flights_[f].lower_room == f * R + c)
        above_hole = footprint(flights_[f].footprint), above = &above_hole;
      rm.floor_instance = b_.begin(class_id::floor, f * R + c);
      b_.slab(cell, level(f) - slab_half, level(f), below);
      rm.ceiling_instance = b_.begin(class_id::ceiling, f * R + c);
      // The ceiling's top from the same expression as the next floor's bottom: they touch.
      b_.slab(cell, level(f) + s_.wall_height, level(f + 1) - slab_half, above);
    }
  }

  void add_door(std::uint32_t a, std::uint32_t b, int axis, const aabb<float>& opening) {
    door dr;
    dr.room_a = a;
    dr.room_b = b;
    dr.normal_axis = axis;
    dr.opening = opening;
    dr.instance = b_.begin(class_id::door, a);
    s_.instances.back().bounds = opening;
    s_.doors.push_back(dr);
  }

  /// Walls at constant y: one instance per maximal run along a grid line, stretched by half a
  /// thickness at both ends so they close the corners (vertical walls fit between them).
  void horizontal_walls(std::uint32_t f) {
    const float t2 = half_wall(), z = level(f), top = z + s_.wall_height, hw = 0.5f * door_width;
    for (int j = 0; j <= g_.rows; ++j) {
      const float y = g_.ys[static_cast<std::size_t>(j)];
      for (int i = 0; i < g_.cols;) {
        if (!g_.used(i, j - 1) && !g_.used(i, j)) {
          ++i;
          continue;
        }
        int end = i;
        while (end < g_.cols && (g_.used(end, j - 1) || g_.used(end, j)))
          ++end;
        std::vector<const door_plan*> gaps;
        for (int k = i; k < end; ++k)
          if (const auto* d = door_of(f, {true, k, j})) gaps.push_back(d);
        b_.begin(class_id::wall, g_.used(i, j) ? room_at(f, i, j) : room_at(f, i, j - 1));
        float x = g_.xs[static_cast<std::size_t>(i)] - t2;
        for (const auto* d : gaps) {
          b_.add(shape::box, {{x, y - t2, z}, {d->centre - hw, y + t2, top}});
          b_.add(shape::box,
                 {{d->centre - hw, y - t2, z + s_.door_height}, {d->centre + hw, y + t2, top}});
          x = d->centre + hw;
        }
        b_.add(shape::box,
               {{x, y - t2, z}, {g_.xs[static_cast<std::size_t>(end)] + t2, y + t2, top}});
        for (const auto* d : gaps)
          add_door(room_at(f, d->edge.i, j - 1), room_at(f, d->edge.i, j), 1,
                   {{d->centre - hw, y - t2, z}, {d->centre + hw, y + t2, z + s_.door_height}});
        i = end;
      }
    }
  }

  /// Walls at constant x: one instance per grid edge, between the horizontal walls.
  void vertical_walls(std::uint32_t f) {
    const float t2 = half_wall(), z = level(f), top = z + s_.wall_height;
    for (int i = 0; i <= g_.cols; ++i)
      for (int j = 0; j < g_.rows; ++j) {
        if (!g_.used(i - 1, j) && !g_.used(i, j)) continue;
        const float x = g_.xs[static_cast<std::size_t>(i)];
        const float y0 = g_.ys[static_cast<std::size_t>(j)] + t2;
        const float y1 = g_.ys[static_cast<std::size_t>(j) + 1] - t2;
        b_.begin(class_id::wall, g_.used(i, j) ? room_at(f, i, j) : room_at(f, i - 1, j));
        const auto* d = door_of(f, {false, i, j});
        if (d == nullptr) {
          b_.add(shape::box, {{x - t2, y0, z}, {x + t2, y1, top}});
          continue;
        }
        const float d0 = d->centre - 0.5f * door_width, d1 = d->centre + 0.5f * door_width;
        b_.add(shape::box, {{x - t2, y0, z}, {x + t2, d0, top}});
        b_.add(shape::box, {{x - t2, d0, z + s_.door_height}, {x + t2, d1, top}});
        b_.add(shape::box, {{x - t2, d1, z}, {x + t2, y1, top}});
        add_door(room_at(f, i - 1, j), room_at(f, i, j), 0,
                 {{x - t2, d0, z}, {x + t2, d1, z + s_.door_height}});
      }
  }

  void flight(std::uint32_t f) {
    stairs st = flights_[f];
    st.instance = b_.begin(class_id::stairs, st.lower_room);
    for (std::uint32_t k = 0; k < st.step_count; ++k) {
      // Riser positions from one expression, so the last one meets the slab hole exactly.
      const float x0 = st.x_start + static_cast<float>(k) * st.tread;
      const float x1 = st.x_start + static_cast<float>(k + 1) * st.tread;
      b_.add(shape::box, {{x0, st.y_min, st.z_base},
                          {x1, st.y_max, st.z_base + st.rise * static_cast<float>(k + 1)}});
    }
    s_.flights.push_back(st);
  }

  scene& s_;
  const grid_layout& g_;
  const std::vector<std::vector<door_plan>>& doors_;
  std::vector<stairs> flights_;
  scene_builder b_;
};

/// Rooms, then per floor: slabs, walls with their doors, the flight up.
inline void build_structure(scene& s, const grid_layout& g,
                            const std::vector<stair_plan>& stair_plans,
                            const std::vector<std::vector<door_plan>>& door_plans) {
  structure_emitter(s, g, stair_plans, door_plans).emit();
}

/// The reserved zones, static obstacles and anchors of every room.
inline std::vector<room_plan> plan_rooms(const scene& s) {
  std::vector<room_plan> plans(s.rooms.size());
  const float t2 = 0.5f * s.wall_thickness;
  for (const door& d : s.doors) {
    const float c = d.normal_axis == 0 ? 0.5f * (d.opening.min.y + d.opening.max.y)
                                       : 0.5f * (d.opening.min.x + d.opening.max.x);
    const float line = d.normal_axis == 0 ? d.opening.min.x + t2 : d.opening.min.y + t2;
    for (int sgn = -1; sgn <= 1; sgn += 2) {
      room_plan& p = plans[sgn < 0 ? d.room_a : d.room_b];
      const float n0 = line + static_cast<float>(sgn) * t2,
                  n1 = n0 + static_cast<float>(sgn) * 1.0f;
      const float a = std::min(n0, n1), e = std::max(n0, n1), w = 0.5f * door_width + 0.1f;
      p.reserved.push_back(d.normal_axis == 0 ? rect{a, c - w, e, c + w}
                                              : rect{c - w, a, c + w, e});
      const float m = n0 + static_cast<float>(sgn) * 0.5f;
      p.anchors.push_back(d.normal_axis == 0 ? point2{m, c} : point2{c, m});
    }
  }
  for (const stairs& st : s.flights) {
    const rect fp = footprint(st.footprint);
    const rect zone{s.rooms[st.lower_room].interior.min.x, fp.y0 - 0.4f, stair_exit(st).x + 0.6f,
                    fp.y1 + 0.4f};
    for (std::uint32_t r : {st.lower_room, st.upper_room}) {
      plans[r].reserved.push_back(zone);
      plans[r].blocked.push_back(fp);
    }
    plans[st.lower_room].anchors.push_back(stair_approach(st));
    plans[st.upper_room].anchors.push_back(stair_exit(st));
  }
  for (std::size_t r = 0; r < s.rooms.size(); ++r)
    for (const point2& v : viewpoints(s.rooms[r])) {
      plans[r].reserved.push_back({v.x - 0.6f, v.y - 0.6f, v.x + 0.6f, v.y + 0.6f});
      plans[r].anchors.push_back(v);
    }
  return plans;
}

}  // namespace disc::sim::detail

// The building of a synthetic scene: a grid of rooms per floor, walls centred on the grid lines
// with door gaps (a random spanning tree of the room adjacency plus a few extra doors), floor and
// ceiling slabs per room, and one straight flight of stairs per pair of floors.
#pragma once

#include <disc/core/error.hpp>
#include <disc/sim/detail/grid.hpp>
#include <disc/sim/detail/random.hpp>
#include <disc/sim/scene_types.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

namespace disc::sim::detail {

inline constexpr float door_width = 1.0f;
inline constexpr float slab_half = 0.15f;  ///< floor box and ceiling box thickness
inline constexpr std::uint32_t stair_steps = 12;
inline constexpr float stair_tread = 0.3f, stair_width = 1.0f, stair_lead = 1.0f;

struct grid_layout {
  int cols = 1, rows = 1, rooms = 1;
  std::vector<float> xs, ys;  ///< grid lines
  [[nodiscard]] bool used(int i, int j) const {
    return i >= 0 && j >= 0 && i < cols && j < rows && j * cols + i < rooms;
  }
};

/// A wall edge of the grid: horizontal (constant y = ys[j], between cells (i, j-1) and (i, j))
/// or vertical (constant x = xs[i], between cells (i-1, j) and (i, j)).
struct grid_edge {
  bool horizontal = false;
  int i = 0, j = 0;
  friend bool operator==(const grid_edge&, const grid_edge&) = default;
};

struct stair_plan {
  int cell = 0;
  int side = 0;  ///< 0: against the low-y wall of the cell, 1: the high-y wall
  [[nodiscard]] grid_edge blocked_edge(const grid_layout& g) const {
    return {true, cell % g.cols, cell / g.cols + side};
  }
};

struct door_plan {
  grid_edge edge;
  float centre = 0;  ///< along the wall
};

inline int find_root(std::vector<int>& parent, int a) {
  while (parent[static_cast<std::size_t>(a)] != a) {
    parent[static_cast<std::size_t>(a)] =
        parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(a)])];
    a = parent[static_cast<std::size_t>(a)];
  }
  return a;
}

/// The interior edges of the grid (both cells used) as (edge, cell a, cell b), a < b.
struct interior_edge {
  grid_edge e;
  int a = 0, b = 0;
};
inline std::vector<interior_edge> interior_edges(const grid_layout& g) {
  std::vector<interior_edge> out;
  for (int j = 0; j < g.rows; ++j)
    for (int i = 0; i < g.cols; ++i) {
      if (!g.used(i, j)) continue;
      if (g.used(i + 1, j)) out.push_back({{false, i + 1, j}, j * g.cols + i, j * g.cols + i + 1});
      if (g.used(i, j + 1)) out.push_back({{true, i, j + 1}, j * g.cols + i, (j + 1) * g.cols + i});
    }
  return out;
}

/// Whether the rooms of a floor stay connected without the `blocked` edges.
inline bool connected_without(const grid_layout& g, const std::vector<grid_edge>& blocked) {
  std::vector<int> parent(static_cast<std::size_t>(g.rooms));
  std::iota(parent.begin(), parent.end(), 0);
  int components = g.rooms;
  for (const auto& ie : interior_edges(g)) {
    if (std::find(blocked.begin(), blocked.end(), ie.e) != blocked.end()) continue;
    const int ra = find_root(parent, ie.a), rb = find_root(parent, ie.b);
    if (ra != rb) parent[static_cast<std::size_t>(ra)] = rb, --components;
  }
  return components == 1;
}

/// One flight per floor pair: a (cell, side) whose wall stays door-free on both floors while
/// both floors stay connected, and that does not coincide with the hole of the flight below.
inline std::vector<stair_plan> plan_stairs(const grid_layout& g, int floors, rng& r) {
  std::vector<stair_plan> out;
  for (int f = 0; f + 1 < floors; ++f) {
    std::vector<stair_plan> candidates;
    for (int c = 0; c < g.rooms; ++c)
      for (int side = 0; side < 2; ++side)
        candidates.push_back({c, side});
    for (std::size_t k = candidates.size(); k > 1; --k)
      std::swap(candidates[k - 1], candidates[r.below(static_cast<std::uint32_t>(k))]);
    bool found = false;
    for (const auto& cand : candidates) {
      if (!out.empty() && out.back().cell == cand.cell && out.back().side == cand.side) continue;
      std::vector<grid_edge> lower{cand.blocked_edge(g)}, upper{cand.blocked_edge(g)};
      if (!out.empty()) lower.push_back(out.back().blocked_edge(g));
      if (!connected_without(g, lower) || !connected_without(g, upper)) continue;
      out.push_back(cand);
      found = true;
      break;
    }
    require(found, "disc::sim::generate_scene",
            "no place for the stairs of floor " + std::to_string(f));
  }
  return out;
}

/// The doors of floor f: a random spanning tree of the allowed interior edges plus extras.
inline std::vector<door_plan> plan_doors(const grid_layout& g,
                                         const std::vector<grid_edge>& blocked, rng& r) {
  auto edges = interior_edges(g);
  for (std::size_t k = edges.size(); k > 1; --k)
    std::swap(edges[k - 1], edges[r.below(static_cast<std::uint32_t>(k))]);
  std::vector<int> parent(static_cast<std::size_t>(g.rooms));
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<door_plan> out;
  for (const auto& ie : edges) {
    if (std::find(blocked.begin(), blocked.end(), ie.e) != blocked.end()) continue;
    const int ra = find_root(parent, ie.a), rb = find_root(parent, ie.b);
    const bool tree = ra != rb;
    if (tree) parent[static_cast<std::size_t>(ra)] = rb;
    if (!tree && !r.chance(0.25f)) continue;
    const float lo = ie.e.horizontal ? g.xs[static_cast<std::size_t>(ie.e.i)]
                                     : g.ys[static_cast<std::size_t>(ie.e.j)];
    const float hi = ie.e.horizontal ? g.xs[static_cast<std::size_t>(ie.e.i) + 1]
                                     : g.ys[static_cast<std::size_t>(ie.e.j) + 1];
    out.push_back({ie.e, r.uniform(lo + 0.9f, hi - 0.9f)});
  }
  return out;
}

/// Appends instances and primitives to a scene; an instance's primitives are contiguous.
struct scene_builder {
  scene& s;
  std::uint32_t begin(std::uint32_t class_id, std::uint32_t room) {
    instance_info info;
    info.id = static_cast<std::uint32_t>(s.instances.size() + 1);
    info.class_id = class_id;
    info.room = room;
    info.first_primitive = static_cast<std::uint32_t>(s.primitives.size());
    s.instances.push_back(info);
    return info.id;
  }
  void add(shape kind, const aabb<float>& b) {
    instance_info& info = s.instances.back();
    s.primitives.push_back({b, info.id, info.class_id, kind});
    ++info.primitive_count;
    info.bounds = merge(info.bounds, b);
  }
  /// A slab [x0, x1] x [y0, y1] x [z0, z1] minus an optional rectangular hole.
  void slab(const rect& r, float z0, float z1, const rect* hole) {
    if (hole == nullptr) {
      add(shape::box, {{r.x0, r.y0, z0}, {r.x1, r.y1, z1}});
      return;
    }
    const rect h = *hole;
    const rect parts[4] = {{r.x0, r.y0, h.x0, r.y1},
                           {h.x1, r.y0, r.x1, r.y1},
                           {h.x0, r.y0, h.x1, h.y0},
                           {h.x0, h.y1, h.x1, r.y1}};
    for (const rect& p : parts)
      if (p.x1 > p.x0 && p.y1 > p.y0) add(shape::box, {{p.x0, p.y0, z0}, {p.x1, p.y1, z1}});
  }
};

}  // namespace disc::sim::detail

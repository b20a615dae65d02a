// The plain host data of a synthetic scene: primitives (boxes, vertical cylinders, spheres) with
// instance and class ids, the instances, and the building's rooms, doors and stairs.
#pragma once

#include <disc/core/error.hpp>
#include <disc/sim/classes.hpp>
#include <disc/spatial/aabb.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace disc::sim {

/// The shape of a primitive, always described by its axis-aligned bounds.
enum class shape : std::uint8_t {
  box,       ///< the bounds themselves
  cylinder,  ///< vertical (z) axis, inscribed in the bounds (square footprint: x and y extents
             ///< equal)
  sphere,    ///< inscribed in the bounds (a cube)
};

/// One solid of the scene. World frame: metres, z up, floor 0 at z = 0.
struct primitive {
  aabb<float> bounds;
  std::uint32_t instance = 0;  ///< > 0; parts of a composite (a table's top and legs) share it
  std::uint32_t class_id = 0;  ///< index into disc::sim::classes
  shape kind = shape::box;
};

/// An instance: an object, a wall run, a room's floor or ceiling, a flight of stairs or a door.
struct instance_info {
  std::uint32_t id = 0;        ///< 1-based; instances[id - 1] describes it
  std::uint32_t class_id = 0;  ///< index into disc::sim::classes
  std::uint32_t room = 0;      ///< the room it belongs to (walls and doors: one of their rooms)
  aabb<float> bounds = aabb<float>::empty();  ///< union of its primitives (doors: the opening)
  std::uint32_t first_primitive = 0;          ///< its primitives are contiguous
  std::uint32_t primitive_count = 0;          ///< 0 for doors (openings are not rendered)
};

/// A room: one cell of a floor's grid.
struct room {
  std::uint32_t floor = 0;
  std::uint32_t cell_x = 0, cell_y = 0;  ///< grid column and row
  aabb<float> interior;                  ///< free space between its walls, floor and ceiling
  std::uint32_t floor_instance = 0, ceiling_instance = 0;
};

/// An opening in the wall between two rooms of one floor.
struct door {
  std::uint32_t instance = 0;
  std::uint32_t room_a = 0, room_b = 0;  ///< room_a < room_b
  int normal_axis = 0;                   ///< 0: the wall is at constant x, 1: at constant y
  aabb<float> opening;                   ///< the gap through the wall, floor to door height
};

/// A straight flight along +x from `lower_room` up to the room above it, against one wall.
struct stairs {
  std::uint32_t instance = 0;
  std::uint32_t lower_room = 0, upper_room = 0;
  float x_start = 0;             ///< x of the first riser
  float y_min = 0, y_max = 0;    ///< the band the steps occupy
  float z_base = 0;              ///< the lower floor's level
  float tread = 0, rise = 0;     ///< step depth along x and height
  std::uint32_t step_count = 0;  ///< the last step's top is the upper floor's level
  aabb<float> footprint;         ///< all steps; also the hole in the slab above

  /// The height of the walking surface at x inside the band: a step's top, or z_base before it.
  [[nodiscard]] float surface_at(float x) const {
    if (x < x_start) return z_base;
    const auto k = static_cast<std::uint32_t>((x - x_start) / tread);
    return z_base + rise * static_cast<float>((k < step_count ? k : step_count - 1) + 1);
  }
};

/// Parameters of disc::sim::generate_scene.
struct scene_config {
  std::uint32_t floors = 1;             ///< stories, >= 1
  std::uint32_t rooms_per_floor = 4;    ///< >= 1; a near-square grid filled row by row
  std::uint32_t objects_per_room = 12;  ///< target; a crowded room may get fewer
  std::uint64_t seed = 1;
};

/// A generated scene (see generate_scene). Instance ids are 1-based and dense.
struct scene {
  scene_config config;
  std::vector<primitive> primitives;
  std::vector<instance_info> instances;
  std::vector<room> rooms;  ///< floor-major: room floor * rooms_per_floor + cell
  std::vector<door> doors;
  std::vector<stairs> flights;
  float story_height = 3.0f;    ///< floor-to-floor
  float wall_height = 2.7f;     ///< floor to ceiling
  float wall_thickness = 0.1f;  ///< walls are centred on the grid lines
  float door_height = 2.1f;

  /// The instance with id `id`; throws disc::error for an unknown id.
  [[nodiscard]] const instance_info& instance(std::uint32_t id) const {
    require(id >= 1 && id <= instances.size(), "disc::sim::scene::instance",
            "unknown instance id " + std::to_string(id) + " (the scene has "
                + std::to_string(instances.size()) + ")");
    return instances[id - 1];
  }
  /// The class id of instance `id`.
  [[nodiscard]] std::uint32_t class_of(std::uint32_t id) const { return instance(id).class_id; }
  /// The bounds of instance `id`.
  [[nodiscard]] aabb<float> bounds_of(std::uint32_t id) const { return instance(id).bounds; }
  /// The ids of the placed objects (not structural, not doors), ascending.
  [[nodiscard]] std::vector<std::uint32_t> object_ids() const {
    std::vector<std::uint32_t> out;
    for (const auto& i : instances)
      if (!is_structural(i.class_id)) out.push_back(i.id);
    return out;
  }
  /// The index of the first room of `floor` (its rooms are the next rooms_per_floor).
  [[nodiscard]] std::uint32_t first_room_of_floor(std::uint32_t floor) const {
    return floor * config.rooms_per_floor;
  }
};

}  // namespace disc::sim

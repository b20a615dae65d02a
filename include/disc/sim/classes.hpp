// The semantic classes of disc's synthetic scenes: structural elements (wall, floor, ceiling,
// stairs, door) and 32 object classes, each with a name for text prompts and a placement rule.
#pragma once

#include <disc/core/config.hpp>

#include <array>
#include <cstdint>
#include <string_view>

namespace disc::sim {

/// Where the scene generator puts objects of a class.
enum class placement : std::uint8_t {
  structural,  ///< built with the building (walls, floors, ...), never placed
  floor,       ///< anywhere on a room's floor, any of four orientations
  wall,        ///< on the floor with its back flush against a wall
  surface,     ///< on a support surface (table top, shelf board, ...)
};

/// One class: its id is its index in `classes`; 0 is "none" (no hit).
struct class_info {
  std::string_view name;
  placement where;
  float weight;  ///< relative frequency among the objects of its placement kind
};

/// Class ids of the structural elements and of every object class.
namespace class_id {
inline constexpr std::uint32_t none = 0, wall = 1, floor = 2, ceiling = 3, stairs = 4, door = 5;
inline constexpr std::uint32_t table = 6, chair = 7, sofa = 8, armchair = 9, bed = 10,
                               nightstand = 11, cabinet = 12, wardrobe = 13, bookshelf = 14,
                               desk = 15, stool = 16, bench = 17, coffee_table = 18,
                               floor_lamp = 19, plant = 20, tv = 21, monitor = 22, laptop = 23,
                               book = 24, bottle = 25, cup = 26, vase = 27, bowl = 28, box = 29,
                               trash_bin = 30, ball = 31, speaker = 32, refrigerator = 33,
                               washing_machine = 34, radiator = 35, globe = 36, table_lamp = 37;
}  // namespace class_id

/// Every class, indexed by class id.
inline constexpr std::array<class_info, 38> classes{{
    {"none", placement::structural, 0},
    {"wall", placement::structural, 0},
    {"floor", placement::structural, 0},
    {"ceiling", placement::structural, 0},
    {"stairs", placement::structural, 0},
    {"door", placement::structural, 0},
    {"table", placement::floor, 3},
    {"chair", placement::floor, 5},
    {"sofa", placement::floor, 1.5f},
    {"armchair", placement::floor, 1.5f},
    {"bed", placement::floor, 1},
    {"nightstand", placement::wall, 1.5f},
    {"cabinet", placement::wall, 2},
    {"wardrobe", placement::wall, 1},
    {"bookshelf", placement::wall, 2},
    {"desk", placement::wall, 2},
    {"stool", placement::floor, 2},
    {"bench", placement::floor, 1},
    {"coffee table", placement::floor, 1.5f},
    {"floor lamp", placement::floor, 1.5f},
    {"plant", placement::floor, 2},
    {"tv", placement::wall, 1},
    {"monitor", placement::surface, 1.5f},
    {"laptop", placement::surface, 1.5f},
    {"book", placement::surface, 4},
    {"bottle", placement::surface, 2},
    {"cup", placement::surface, 2},
    {"vase", placement::surface, 1.5f},
    {"bowl", placement::surface, 1.5f},
    {"box", placement::floor, 2},
    {"trash bin", placement::floor, 1.5f},
    {"ball", placement::floor, 1},
    {"speaker", placement::surface, 1},
    {"refrigerator", placement::wall, 0.7f},
    {"washing machine", placement::wall, 0.7f},
    {"radiator", placement::wall, 1.5f},
    {"globe", placement::surface, 0.7f},
    {"table lamp", placement::surface, 1.5f},
}};

/// The number of classes including "none" (class ids are < class_count).
inline constexpr std::uint32_t class_count = static_cast<std::uint32_t>(classes.size());

/// The name of a class id ("none" for an id out of range).
constexpr std::string_view class_name(std::uint32_t id) {
  return id < class_count ? classes[id].name : classes[0].name;
}

/// True for wall, floor, ceiling, stairs and door (ids 1-5). A range check on constants, so
/// kernels may call it (the class table itself lives in host memory only).
DISC_HD constexpr bool is_structural(std::uint32_t id) {
  return id >= class_id::wall && id <= class_id::door;
}

namespace detail {
constexpr bool structural_ids_match_table() {
  for (std::uint32_t id = 0; id < class_count; ++id)
    if (is_structural(id) != (id > 0 && classes[id].where == placement::structural)) return false;
  return true;
}
static_assert(structural_ids_match_table(), "structural classes must be ids 1-5");
}  // namespace detail

}  // namespace disc::sim

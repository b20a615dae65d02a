// disc::sim::generate_scene: determinism per seed, no interpenetration (brute force over all
// primitive pairs), consistent instance tables, reachable rooms and passable doors, errors.
#include "../support/test_support.hpp"

#include <disc/sim.hpp>

#include <algorithm>
#include <cstring>
#include <set>
#include <string>
#include <vector>

namespace sim_scene_test {

inline disc::sim::scene make(std::uint32_t floors, std::uint32_t rooms, std::uint32_t objects,
                             std::uint64_t seed) {
  disc::sim::scene_config c;
  c.floors = floors;
  c.rooms_per_floor = rooms;
  c.objects_per_room = objects;
  c.seed = seed;
  return disc::sim::generate_scene(c);
}

inline bool same(const disc::sim::primitive& a, const disc::sim::primitive& b) {
  return a.bounds.min == b.bounds.min && a.bounds.max == b.bounds.max && a.instance == b.instance
         && a.class_id == b.class_id && a.kind == b.kind;
}

/// Pairs of primitives of different instances whose bounds overlap with positive volume.
inline std::size_t interpenetrating_pairs(const disc::sim::scene& s) {
  std::size_t bad = 0;
  const auto& p = s.primitives;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j)
      if (p[i].instance != p[j].instance
          && disc::sim::detail::interpenetrate(p[i].bounds, p[j].bounds)) {
        if (bad < 5)
          UNSCOPED_INFO("primitives " << i << " and " << j << " (instances " << p[i].instance
                                      << ", " << p[j].instance << ") interpenetrate");
        ++bad;
      }
  return bad;
}

inline bool inside(const disc::aabb<float>& in, const disc::aabb<float>& b) {
  return b.min.x >= in.min.x && b.min.y >= in.min.y && b.min.z >= in.min.z && b.max.x <= in.max.x
         && b.max.y <= in.max.y && b.max.z <= in.max.z;
}

/// Rooms reachable from room 0 through doors and stairs.
inline std::size_t reachable_rooms(const disc::sim::scene& s) {
  std::vector<std::vector<std::uint32_t>> adj(s.rooms.size());
  for (const auto& d : s.doors)
    adj[d.room_a].push_back(d.room_b), adj[d.room_b].push_back(d.room_a);
  for (const auto& f : s.flights)
    adj[f.lower_room].push_back(f.upper_room), adj[f.upper_room].push_back(f.lower_room);
  std::vector<bool> seen(s.rooms.size(), false);
  std::vector<std::uint32_t> stack{0};
  std::size_t n = 0;
  while (!stack.empty()) {
    const auto r = stack.back();
    stack.pop_back();
    if (seen[r]) continue;
    seen[r] = true;
    ++n;
    for (auto q : adj[r])
      stack.push_back(q);
  }
  return n;
}

inline void check_scene(const disc::sim::scene& s) {
  using namespace disc::sim;
  const std::uint32_t R = s.config.rooms_per_floor;
  REQUIRE(s.rooms.size() == std::size_t{s.config.floors} * R);
  REQUIRE(s.flights.size() == s.config.floors - 1);
  CHECK(interpenetrating_pairs(s) == 0);
  CHECK(reachable_rooms(s) == s.rooms.size());
  // Instances: dense ids, contiguous primitives, bounds the union of their primitives.
  std::size_t next = 0;
  for (std::size_t k = 0; k < s.instances.size(); ++k) {
    const auto& in = s.instances[k];
    REQUIRE(in.id == k + 1);
    REQUIRE(in.class_id < class_count);
    REQUIRE(in.room < s.rooms.size());
    if (in.class_id == class_id::door) {
      REQUIRE(in.primitive_count == 0);
      continue;
    }
    REQUIRE(in.primitive_count > 0);
    REQUIRE(in.first_primitive == next);
    next += in.primitive_count;
    auto b = disc::aabb<float>::empty();
    for (std::uint32_t q = in.first_primitive; q < in.first_primitive + in.primitive_count; ++q) {
      REQUIRE(s.primitives[q].instance == in.id);
      REQUIRE(s.primitives[q].class_id == in.class_id);
      b = disc::merge(b, s.primitives[q].bounds);
    }
    REQUIRE(b.min == in.bounds.min);
    REQUIRE(b.max == in.bounds.max);
    REQUIRE(s.class_of(in.id) == in.class_id);
    if (!is_structural(in.class_id)) {
      CHECK(inside(s.rooms[in.room].interior, in.bounds));
      CHECK(classes[in.class_id].where != placement::structural);
    }
  }
  REQUIRE(next == s.primitives.size());
  // Doors: between neighbouring rooms of one floor, and their openings are clear.
  for (const auto& d : s.doors) {
    REQUIRE(d.room_a < d.room_b);
    REQUIRE(s.rooms[d.room_a].floor == s.rooms[d.room_b].floor);
    const auto& a = s.rooms[d.room_a];
    const auto& b = s.rooms[d.room_b];
    CHECK(std::abs(static_cast<int>(a.cell_x) - static_cast<int>(b.cell_x))
              + std::abs(static_cast<int>(a.cell_y) - static_cast<int>(b.cell_y))
          == 1);
    REQUIRE(s.class_of(d.instance) == class_id::door);
    for (const auto& p : s.primitives)
      CHECK_FALSE(detail::interpenetrate(p.bounds, d.opening));
  }
  // Stairs: one step per rise, from the lower floor to the upper one, in the two rooms.
  for (const auto& f : s.flights) {
    REQUIRE(s.rooms[f.upper_room].floor == s.rooms[f.lower_room].floor + 1);
    CHECK(f.z_base == s.rooms[f.lower_room].interior.min.z);
    CHECK(f.z_base + f.rise * static_cast<float>(f.step_count)
          == Approx(s.rooms[f.upper_room].interior.min.z).margin(1e-5));
    REQUIRE(s.instance(f.instance).primitive_count == f.step_count);
  }
}

}  // namespace sim_scene_test

TEST_CASE("sim classes: names, placements and ids", "[sim][scene]") {
  using namespace sim_scene_test;
  using namespace disc::sim;
  std::set<std::string_view> names;
  std::size_t objects = 0;
  for (std::uint32_t c = 0; c < class_count; ++c) {
    names.insert(class_name(c));
    if (!is_structural(c) && c != 0) ++objects;
  }
  CHECK(names.size() == class_count);
  CHECK(objects >= 30);
  CHECK(class_name(class_id::table) == "table");
  CHECK(class_name(class_id::wall) == "wall");
  CHECK(class_name(1000) == "none");
  CHECK(is_structural(class_id::door));
  CHECK_FALSE(is_structural(class_id::none));
  CHECK_FALSE(is_structural(class_id::chair));
}

TEST_CASE("sim scene: deterministic per seed", "[sim][scene]") {
  using namespace sim_scene_test;
  const auto a = make(2, 5, 15, 7), b = make(2, 5, 15, 7), c = make(2, 5, 15, 8);
  REQUIRE(a.primitives.size() == b.primitives.size());
  for (std::size_t i = 0; i < a.primitives.size(); ++i)
    REQUIRE(same(a.primitives[i], b.primitives[i]));
  REQUIRE(a.instances.size() == b.instances.size());
  bool differs = a.primitives.size() != c.primitives.size();
  for (std::size_t i = 0; !differs && i < a.primitives.size(); ++i)
    differs = !same(a.primitives[i], c.primitives[i]);
  CHECK(differs);
}

TEST_CASE("sim scene: consistent, reachable, no interpenetration", "[sim][scene]") {
  using namespace sim_scene_test;
  struct cfg {
    std::uint32_t floors, rooms, objects;
  };
  const cfg configs[] = {{1, 1, 0},  {1, 1, 10}, {1, 2, 12}, {2, 1, 8},
                         {3, 3, 10}, {2, 5, 20}, {3, 2, 40}, {1, 7, 25}};
  for (const auto& c : configs)
    for (std::uint64_t seed : {1ull, 2ull, 99ull}) {
      INFO("floors " << c.floors << " rooms " << c.rooms << " objects " << c.objects << " seed "
                     << seed);
      check_scene(make(c.floors, c.rooms, c.objects, seed));
    }
}

TEST_CASE("sim scene: demo and benchmark sizes", "[sim][scene]") {
  using namespace sim_scene_test;
  const auto demo = make(2, 10, 25, 1);
  check_scene(demo);
  CHECK(demo.object_ids().size() >= 500);
  const auto bench = make(3, 14, 50, 1);
  CHECK(bench.rooms.size() >= 40);
  CHECK(bench.object_ids().size() >= 2000);
  CHECK(interpenetrating_pairs(bench) == 0);
  CHECK(reachable_rooms(bench) == bench.rooms.size());
}

TEST_CASE("sim scene: composites share one instance and objects use many classes", "[sim][scene]") {
  using namespace sim_scene_test;
  const auto s = make(2, 6, 30, 3);
  std::set<std::uint32_t> classes_used;
  std::size_t composites = 0;
  for (auto id : s.object_ids()) {
    classes_used.insert(s.class_of(id));
    if (s.instance(id).primitive_count > 1) ++composites;
  }
  CHECK(classes_used.size() >= 25);
  CHECK(composites > s.object_ids().size() / 3);
  for (const auto& in : s.instances)
    if (in.class_id == disc::sim::class_id::table) CHECK(in.primitive_count == 5);  // top + 4 legs
}

TEST_CASE("sim scene: errors", "[sim][scene]") {
  using namespace sim_scene_test;
  disc::sim::scene_config c;
  c.floors = 0;
  disc_test::require_disc_error([&] { (void)disc::sim::generate_scene(c); },
                                "floors must be in [1, 64]");
  c.floors = 1;
  c.rooms_per_floor = 0;
  disc_test::require_disc_error([&] { (void)disc::sim::generate_scene(c); }, "rooms_per_floor");
  c.rooms_per_floor = 2;
  c.objects_per_room = 5000;
  disc_test::require_disc_error([&] { (void)disc::sim::generate_scene(c); }, "objects_per_room");
  const auto s = make(1, 1, 2, 1);
  disc_test::require_disc_error([&] { (void)s.instance(0); }, "unknown instance id 0");
  disc_test::require_disc_error([&] { (void)s.class_of(100000); }, "unknown instance id 100000");
}

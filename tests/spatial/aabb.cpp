// disc::aabb: construction checks and the box geometry, in float and double.
#include "../support/test_support.hpp"

#include <disc/spatial.hpp>

#include <limits>

namespace spatial_aabb_test {

template <class T>
disc::aabb<T> box(T x0, T y0, T z0, T x1, T y1, T z1) {
  return disc::aabb<T>{{x0, y0, z0}, {x1, y1, z1}};
}

}  // namespace spatial_aabb_test

using namespace spatial_aabb_test;

TEMPLATE_TEST_CASE("aabb geometry", "[spatial]", float, double) {
  using T = TestType;
  const auto a = box<T>(0, 0, 0, 2, 2, 2);
  const auto b = box<T>(1, 1, 1, 3, 3, 3);
  const auto face = box<T>(2, 0, 0, 4, 2, 2);  // shares the face x = 2 with a
  const auto far = box<T>(5, 5, 5, 6, 6, 6);

  SECTION("empty is the identity of merge and intersects nothing") {
    const auto e = disc::aabb<T>::empty();
    REQUIRE(disc::is_empty(e));
    REQUIRE_FALSE(disc::is_valid(e));
    const auto m = disc::merge(e, a);
    REQUIRE((m.min.x == 0 && m.max.z == 2));
    REQUIRE_FALSE(disc::intersects(e, a));
    REQUIRE(disc::volume(e) == T(0));
    REQUIRE(disc::contains(a, e));
  }
  SECTION("expand, merge, inflate, centroid") {
    const auto ex = disc::expand(a, disc::vec3<T>{-1, 5, 1});
    REQUIRE((ex.min.x == -1 && ex.max.y == 5 && ex.min.z == 0 && ex.max.z == 2));
    const auto m = disc::merge(a, far);
    REQUIRE((m.min.x == 0 && m.max.x == 6));
    const auto g = disc::inflate(a, T(0.5));
    REQUIRE((g.min.y == T(-0.5) && g.max.z == T(2.5)));
    const auto c = disc::centroid(b);
    REQUIRE((c.x == 2 && c.y == 2 && c.z == 2));
  }
  SECTION("intersects and contains are closed") {
    REQUIRE(disc::intersects(a, b));
    REQUIRE(disc::intersects(a, face));
    REQUIRE(disc::intersects(face, a));
    REQUIRE_FALSE(disc::intersects(a, far));
    REQUIRE(disc::intersects(disc::inflate(a, T(3)), far));
    REQUIRE(disc::contains(a, disc::vec3<T>{2, 2, 2}));
    REQUIRE_FALSE(disc::contains(a, disc::vec3<T>{2, 2, T(2.5)}));
    REQUIRE(disc::contains(box<T>(-1, -1, -1, 3, 3, 3), a));
    REQUIRE_FALSE(disc::contains(a, b));
    const auto point = box<T>(1, 1, 1, 1, 1, 1);
    REQUIRE(disc::is_valid(point));
    REQUIRE(disc::intersects(point, a));
    REQUIRE(disc::contains(a, point));
  }
  SECTION("volume and iou") {
    REQUIRE(disc::volume(a) == T(8));
    REQUIRE(disc::volume(box<T>(0, 0, 0, 1, 1, 0)) == T(0));
    REQUIRE(disc::iou(a, a) == T(1));
    REQUIRE(disc::iou(a, b) == Approx(1.0 / 15.0));
    REQUIRE(disc::iou(a, far) == T(0));
    REQUIRE(disc::iou(a, face) == T(0));
    const auto flat = box<T>(0, 0, 1, 1, 1, 1);
    REQUIRE(disc::iou(flat, flat) == T(0));  // no union volume
  }
  SECTION("squared distances") {
    REQUIRE(disc::distance_squared(a, disc::vec3<T>{1, 1, 1}) == T(0));
    REQUIRE(disc::distance_squared(a, disc::vec3<T>{5, 2, -4}) == T(9 + 0 + 16));
    REQUIRE(disc::distance_squared(a, far) == T(3 * 9));
    REQUIRE(disc::distance_squared(a, face) == T(0));
    REQUIRE(disc::distance_squared(far, a) == disc::distance_squared(a, far));
  }
}

TEMPLATE_TEST_CASE("aabb construction rejects invalid boxes", "[spatial]", float, double) {
  using T = TestType;
  using P = disc::vec3<T>;
  const T nan = std::numeric_limits<T>::quiet_NaN();
  const T inf = std::numeric_limits<T>::infinity();
  REQUIRE(disc::is_valid(disc::make_aabb(P{0, 0, 0}, P{1, 0, 2})));
  disc_test::require_disc_error(
      [&] {
        (void)disc::make_aabb(P{0, 2, 0}, P{1, 1, 1});
      },
      "disc::make_aabb: min > max on axis 1");
  disc_test::require_disc_error(
      [&] {
        (void)disc::make_aabb(P{0, 0, nan}, P{1, 1, 1});
      },
      "disc::make_aabb: coordinate on axis 2 is not finite");
  disc_test::require_disc_error(
      [&] {
        (void)disc::make_aabb(P{0, 0, 0}, P{inf, 1, 1});
      },
      "axis 0 is not finite");
  const auto c = disc::make_aabb_centered(P{1, 1, 1}, P{1, 0, 2});
  REQUIRE((c.min.x == 0 && c.max.x == 2 && c.min.y == 1 && c.max.z == 3));
  disc_test::require_disc_error(
      [&] {
        (void)disc::make_aabb_centered(P{0, 0, 0}, P{1, -1, 1});
      },
      "disc::make_aabb_centered: half extent on axis 1");
  REQUIRE_FALSE(disc::is_valid(disc::aabb<T>{{0, 0, 0}, {1, nan, 1}}));
  REQUIRE_FALSE(disc::is_valid(disc::aabb<T>{{0, 0, 0}, {1, 1, -1}}));
}

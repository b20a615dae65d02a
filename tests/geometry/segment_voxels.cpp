// disc::voxelize_segments against a brute-force (segment, voxel) map: random segments with keep
// flags, normals and non-finite points, both sort paths (frame-relative and full keys), empty
// and single-point segments, exact plane normals, and input checks.
#include "../support/test_support.hpp"

#include <disc/geometry/segment_voxels.hpp>

#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <tuple>
#include <vector>

namespace geometry_segment_voxels_test {

struct cloud {
  std::vector<disc::vec3f> points, normals;
  std::vector<std::uint32_t> offsets;
  std::vector<std::uint8_t> keep;
};

/// `segments` segments of random sizes (some empty) around random centres; a few NaN points and
/// dropped points; coordinates spread by `spread` metres.
inline cloud random_cloud(std::uint64_t seed, int segments, float spread) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> size(0, 400);
  std::uniform_real_distribution<float> centre(-spread, spread), local(-0.15f, 0.15f), unit(-1, 1);
  cloud c;
  c.offsets.push_back(0);
  for (int s = 0; s < segments; ++s) {
    const int n = s % 7 == 3 ? 0 : (s % 11 == 5 ? 1 : size(rng));
    const disc::vec3f o{centre(rng), centre(rng), centre(rng)};
    for (int i = 0; i < n; ++i) {
      disc::vec3f p{o.x + local(rng), o.y + local(rng), o.z + local(rng)};
      if (i % 97 == 13) p.y = std::numeric_limits<float>::quiet_NaN();
      if (i % 31 == 7) p = c.points.empty() ? p : c.points.back();  // exact duplicates
      c.points.push_back(p);
      c.normals.push_back({unit(rng), unit(rng), unit(rng)});
      c.keep.push_back(i % 5 == 4 ? 0 : 1);
    }
    c.offsets.push_back(static_cast<std::uint32_t>(c.points.size()));
  }
  return c;
}

struct expected_voxel {
  std::uint32_t count = 0;
  double sx = 0, sy = 0, sz = 0;
  disc::vec3f n{}, d{};
};

inline disc::vec3f unit_or_zero(disc::vec3f a) {
  const float l = disc::norm(a);
  return l > 0 ? a * (1.0f / l) : disc::vec3f{0, 0, 0};
}

/// (segment, key bits) -> sums, by brute force over the points.
inline std::map<std::pair<std::uint32_t, std::uint64_t>, expected_voxel> brute_force(
    const cloud& c, float size, disc::vec3f eye, bool use_keep, std::size_t& non_finite) {
  std::map<std::pair<std::uint32_t, std::uint64_t>, expected_voxel> m;
  non_finite = 0;
  for (std::uint32_t s = 0; s + 1 < c.offsets.size(); ++s)
    for (std::uint32_t i = c.offsets[s]; i < c.offsets[s + 1]; ++i) {
      if (use_keep && !c.keep[i]) continue;
      const disc::vec3f p = c.points[i];
      if (!disc::is_finite(p)) {
        ++non_finite;
        continue;
      }
      const auto k = disc::voxel_key::pack(static_cast<std::int32_t>(std::floor(p.x / size)),
                                           static_cast<std::int32_t>(std::floor(p.y / size)),
                                           static_cast<std::int32_t>(std::floor(p.z / size)));
      auto& e = m[{s, k.bits}];
      ++e.count;
      e.sx += p.x;
      e.sy += p.y;
      e.sz += p.z;
      e.n = e.n + c.normals[i];
      e.d = e.d + unit_or_zero(p - eye);
    }
  return m;
}

inline void require_near(disc::vec3f a, disc::vec3f b, float tol) {
  INFO("(" << a.x << ", " << a.y << ", " << a.z << ") vs (" << b.x << ", " << b.y << ", " << b.z
           << ")");
  REQUIRE(std::abs(a.x - b.x) <= tol);
  REQUIRE(std::abs(a.y - b.y) <= tol);
  REQUIRE(std::abs(a.z - b.z) <= tol);
}

template <class P>
void check_against_brute_force(const P& policy, const cloud& c, float size, bool use_keep) {
  const disc::vec3f eye{0.3f, -0.2f, 1.1f};
  auto pts = disc_test::on(policy, c.points);
  auto nrm = disc_test::on(policy, c.normals);
  auto off = disc_test::on(policy, c.offsets);
  auto keep = disc_test::on(policy, c.keep);
  const auto r = disc::voxelize_segments(
      policy, pts, off,
      use_keep ? disc::view<const std::uint8_t>(keep.view()) : disc::view<const std::uint8_t>{},
      nrm.view(), eye, {size});
  {  // the unchecked overload (offsets trusted, not copied to the host) gives the same voxels
    const auto u = disc::voxelize_segments(
        policy, disc::unchecked, disc::view<const disc::vec3f>(pts.view()),
        disc::view<const std::uint32_t>(off.view()),
        use_keep ? disc::view<const std::uint8_t>(keep.view()) : disc::view<const std::uint8_t>{},
        nrm.view(), eye, {size});
    REQUIRE(u.segment_count == r.segment_count);
    REQUIRE(u.skipped_non_finite == r.skipped_non_finite);
    REQUIRE(disc::to_host(policy, u.offsets) == disc::to_host(policy, r.offsets));
    REQUIRE(disc::to_host(policy, u.keys) == disc::to_host(policy, r.keys));
    REQUIRE(disc::to_host(policy, u.counts) == disc::to_host(policy, r.counts));
    REQUIRE(disc::to_host(policy, u.centroids) == disc::to_host(policy, r.centroids));
  }
  std::size_t non_finite = 0;
  const auto expected = brute_force(c, size, eye, use_keep, non_finite);
  REQUIRE(r.skipped_non_finite == non_finite);
  REQUIRE(r.segment_count == c.offsets.size() - 1);
  REQUIRE(r.size() == expected.size());
  const auto offsets = disc::to_host(policy, r.offsets);
  const auto keys = disc::to_host(policy, r.keys);
  const auto counts = disc::to_host(policy, r.counts);
  const auto centroids = disc::to_host(policy, r.centroids);
  const auto normals = disc::to_host(policy, r.normals);
  const auto dirs = disc::to_host(policy, r.view_dirs);
  REQUIRE(offsets.front() == 0);
  REQUIRE(offsets.back() == expected.size());
  auto it = expected.begin();
  for (std::uint32_t s = 0; s + 1 < offsets.size(); ++s)
    for (std::uint32_t v = offsets[s]; v < offsets[s + 1]; ++v, ++it) {
      REQUIRE(it->first.first == s);  // segment-major, keys ascending within (std::map order)
      REQUIRE(keys[v].bits == it->first.second);
      const expected_voxel& e = it->second;
      REQUIRE(counts[v] == e.count);
      const double inv = 1.0 / e.count;
      require_near(centroids[v],
                   {static_cast<float>(e.sx * inv), static_cast<float>(e.sy * inv),
                    static_cast<float>(e.sz * inv)},
                   2e-5f
                       * (1 + std::abs(centroids[v].x) + std::abs(centroids[v].y)
                          + std::abs(centroids[v].z)));
      require_near(normals[v], unit_or_zero(e.n), 1e-4f);
      require_near(dirs[v], unit_or_zero(e.d), 1e-4f);
    }
}

}  // namespace geometry_segment_voxels_test

TEMPLATE_TEST_CASE("voxelize_segments matches brute force", "[geometry]", DISC_TEST_POLICIES) {
  using namespace geometry_segment_voxels_test;
  const auto policy = disc_test::make_policy<TestType>();
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const cloud c = random_cloud(seed, 60, 4.0f);
    check_against_brute_force(policy, c, 0.025f, true);
    check_against_brute_force(policy, c, 0.05f, false);
  }
  // Bounds spanning more than 2^32 cells take the two-sort path.
  check_against_brute_force(policy, random_cloud(7, 40, 5000.0f), 0.01f, true);
}

TEMPLATE_TEST_CASE("voxelize_segments of empty inputs and single points", "[geometry]",
                   DISC_TEST_POLICIES) {
  using namespace geometry_segment_voxels_test;
  const auto policy = disc_test::make_policy<TestType>();
  cloud none;
  none.offsets = {0, 0, 0};
  check_against_brute_force(policy, none, 0.025f, false);
  cloud one;
  one.points = {{-0.0125f, 0.0f, 1e-7f}};
  one.normals = {{0, 0, 1}};
  one.keep = {1};
  one.offsets = {0, 0, 1, 1};
  check_against_brute_force(policy, one, 0.025f, true);
  one.keep = {0};
  check_against_brute_force(policy, one, 0.025f, true);
}

TEMPLATE_TEST_CASE("voxelize_segments without normals gives zero normals", "[geometry]",
                   DISC_TEST_POLICIES) {
  using namespace geometry_segment_voxels_test;
  const auto policy = disc_test::make_policy<TestType>();
  const std::vector<disc::vec3f> p{{0.01f, 0.01f, 0.01f}, {0.02f, 0.01f, 0.01f}, {1, 1, 1}};
  const std::vector<std::uint32_t> off{0, 3};
  const auto r = disc::voxelize_segments(policy, disc_test::on(policy, p),
                                         disc_test::on(policy, off), {}, {}, {0, 0, 0}, {0.1f});
  REQUIRE(r.size() == 2);
  for (const auto& n : disc::to_host(policy, r.normals))
    require_near(n, {0, 0, 0}, 0);
  const auto d = disc::to_host(policy, r.view_dirs);
  require_near(d[1], unit_or_zero({1, 1, 1}), 1e-6f);
  REQUIRE(disc::to_host(policy, r.counts) == std::vector<std::uint32_t>{2, 1});
}

TEMPLATE_TEST_CASE("voxelize_segments checks its inputs", "[geometry]", DISC_TEST_POLICIES) {
  using namespace geometry_segment_voxels_test;
  const auto policy = disc_test::make_policy<TestType>();
  const std::vector<disc::vec3f> p{{0, 0, 0}, {1, 1, 1}};
  auto pts = disc_test::on(policy, p);
  auto run = [&](std::vector<std::uint32_t> off, std::vector<std::uint8_t> keep, float size,
                 disc::vec3f eye) {
    auto o = disc_test::on(policy, off);
    auto k = disc_test::on(policy, keep);
    (void)disc::voxelize_segments(policy, pts, o, disc::view<const std::uint8_t>(k.view()), {}, eye,
                                  {size});
  };
  const float nan = std::numeric_limits<float>::quiet_NaN();
  disc_test::require_disc_error([&] { run({0, 2}, {1, 1}, 0, {0, 0, 0}); }, "voxel size");
  disc_test::require_disc_error([&] { run({0, 2}, {1, 1}, nan, {0, 0, 0}); }, "voxel size");
  disc_test::require_disc_error([&] { run({0, 2}, {1}, 0.1f, {0, 0, 0}); }, "keep has 1 flags");
  disc_test::require_disc_error([&] { run({0, 2}, {1, 1}, 0.1f, {nan, 0, 0}); }, "camera centre");
  disc_test::require_disc_error([&] { run({0, 1}, {1, 1}, 0.1f, {0, 0, 0}); }, "must end at");
  disc_test::require_disc_error([&] { run({}, {1, 1}, 0.1f, {0, 0, 0}); }, "n_segments + 1");
  {  // unchecked: a missing offsets array and bad sizes are still errors
    auto none = disc_test::on(policy, std::vector<std::uint32_t>{});
    auto two = disc_test::on(policy, std::vector<std::uint32_t>{0, 2});
    auto unchecked = [&](auto& o, float size) {
      (void)disc::voxelize_segments(
          policy, disc::unchecked, disc::view<const disc::vec3f>(pts.view()),
          disc::view<const std::uint32_t>(o.view()), {}, {}, disc::vec3f{0, 0, 0}, {size});
    };
    disc_test::require_disc_error([&] { unchecked(none, 0.1f); },
                                  "disc::voxelize_segments: segment offsets need n_segments + 1");
    disc_test::require_disc_error([&] { unchecked(two, 0.0f); }, "voxel size");
  }
  disc_test::require_disc_error(
      [&] {
        run({0, 2}, {1, 1}, 1e-7f, {0, 0, 0});
      },
      "point 1 lies outside the voxel key range");
  // A dropped point may lie outside the key range.
  run({0, 2}, {1, 0}, 1e-7f, {0, 0, 0});
}

// disc::sim::coverage_analysis: the surface model against a dense-sampling brute force on a
// hand-made room (contacts hide feet, backs and table-leg tops), analytic visible faces of a box
// from one pose, a camera inside an object, an empty scene, a generated scene (every hit in the
// model, backends identical), errors.
#include "../support/test_support.hpp"

#include <disc/sim.hpp>

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

namespace sim_coverage_test {

using prim = disc::sim::primitive;
using disc::sim::shape;

inline prim make_prim(disc::vec3f lo, disc::vec3f hi, std::uint32_t id, shape k = shape::box) {
  return {{lo, hi}, id, 1, k};
}

/// A scene of the given primitives; instance ids must be 1..N.
inline disc::sim::scene scene_of(const std::vector<prim>& prims) {
  disc::sim::scene s;
  s.primitives = prims;
  std::uint32_t n = 0;
  for (const auto& p : prims)
    n = std::max(n, p.instance);
  for (std::uint32_t id = 1; id <= n; ++id)
    s.instances.push_back({id, 1, 0, disc::aabb<float>::empty(), 0, 1});
  return s;
}

inline Eigen::Matrix4f look_at(Eigen::Vector3f eye, Eigen::Vector3f target) {
  const Eigen::Vector3f f = (target - eye).normalized();
  const Eigen::Vector3f right = f.cross(Eigen::Vector3f(0, 0, 1)).normalized();
  Eigen::Matrix4f T = Eigen::Matrix4f::Identity();
  T.block<3, 1>(0, 0) = right;
  T.block<3, 1>(0, 1) = f.cross(right);
  T.block<3, 1>(0, 2) = f;
  T.block<3, 1>(0, 3) = eye;
  return T;
}

inline disc::pinhole_camera vga() {
  return {525.0f, 525.0f, 319.5f, 239.5f, 640, 480};
}

using code_set = std::set<std::uint64_t>;

inline code_set to_set(const std::vector<std::uint64_t>& v) {
  return code_set(v.begin(), v.end());
}

/// The model's codes and the observed ones, on the host.
template <class P, class A>
std::pair<code_set, code_set> codes_of(const P& policy, const A& a) {
  const auto model = disc::to_host(policy, a.surface_codes());
  const auto seen = disc::to_host(policy, a.observed_flags());
  code_set all(model.begin(), model.end()), observed;
  for (std::size_t i = 0; i < model.size(); ++i)
    if (seen[i]) observed.insert(model[i]);
  return {all, observed};
}

/// Codes of the cells (i, j, k) of a box of cells with predicate keep(i, j, k).
template <class F>
code_set cells(const disc::sim::voxel_coder& c, const int lo[3], const int hi[3], std::uint32_t id,
               F keep) {
  code_set out;
  for (int i = lo[0]; i <= hi[0]; ++i)
    for (int j = lo[1]; j <= hi[1]; ++j)
      for (int k = lo[2]; k <= hi[2]; ++k)
        if (keep(i, j, k)) out.insert(c.code(c.index(i, j, k), id));
  return out;
}

/// Whether p lies inside or on q grown by 1e-4 (computed in double).
inline bool inside_of(const prim& q, const double p[3]) {
  const double e = 1e-4, lo[3] = {q.bounds.min.x, q.bounds.min.y, q.bounds.min.z},
               hi[3] = {q.bounds.max.x, q.bounds.max.y, q.bounds.max.z};
  double d2 = 0;
  for (int a = 0; a < 3; ++a) {
    if (p[a] < lo[a] - e || p[a] > hi[a] + e) return false;
    const double c = 0.5 * (lo[a] + hi[a]);
    if (a < 2 || q.kind == shape::sphere) d2 += (p[a] - c) * (p[a] - c);
  }
  const double r = 0.5 * (hi[0] - lo[0]) + e;
  return q.kind == shape::box || d2 <= r * r;
}

/// Dense points on the surface of q: a 2.5 mm grid on box faces and cylinder caps (plus the
/// rims), 1 mm steps around curves; both ends of every extent included.
template <class Emit>
void sample(const prim& q, Emit&& emit) {
  const double lo[3] = {q.bounds.min.x, q.bounds.min.y, q.bounds.min.z},
               hi[3] = {q.bounds.max.x, q.bounds.max.y, q.bounds.max.z};
  const auto steps = [](double len, double h) {
    return std::max(1, int(std::ceil(len / h)));
  };
  const auto at = [&](int a, int i, int n) {
    return i == n ? hi[a] : lo[a] + (hi[a] - lo[a]) * i / n;
  };
  const double r = 0.5 * (hi[0] - lo[0]), cx = lo[0] + r, cy = lo[1] + r, cz = lo[2] + r;
  if (q.kind == shape::box) {
    for (int a = 0; a < 3; ++a)
      for (int side = 0; side < 2; ++side) {
        const int u = (a + 1) % 3, v = (a + 2) % 3, nu = steps(hi[u] - lo[u], 0.0025),
                  nv = steps(hi[v] - lo[v], 0.0025);
        for (int i = 0; i <= nu; ++i)
          for (int j = 0; j <= nv; ++j) {
            double p[3];
            p[a] = side ? hi[a] : lo[a], p[u] = at(u, i, nu), p[v] = at(v, j, nv);
            emit(p);
          }
      }
    return;
  }
  const int around = steps(2 * M_PI * r, 0.001);
  if (q.kind == shape::cylinder) {
    const int up = steps(hi[2] - lo[2], 0.0025);
    for (int i = 0; i < around; ++i)
      for (int j = 0; j <= up; ++j) {
        const double t = 2 * M_PI * i / around,
                     p[3] = {cx + r * std::cos(t), cy + r * std::sin(t), at(2, j, up)};
        emit(p);
      }
    const int n = steps(2 * r, 0.0025);
    for (int side = 0; side < 2; ++side)
      for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j) {
          const double p[3] = {at(0, i, n), at(1, j, n), side ? hi[2] : lo[2]};
          if ((p[0] - cx) * (p[0] - cx) + (p[1] - cy) * (p[1] - cy) <= r * r) emit(p);
        }
    return;
  }
  const int rings = steps(M_PI * r, 0.001);
  for (int i = 0; i <= rings; ++i) {
    const double phi = M_PI * i / rings;
    for (int j = 0; j < around; ++j) {
      const double t = 2 * M_PI * j / around,
                   p[3] = {cx + r * std::sin(phi) * std::cos(t),
                           cy + r * std::sin(phi) * std::sin(t), cz + r * std::cos(phi)};
      emit(p);
    }
  }
}

/// The brute-force model: the voxels of the sampled points inside no other primitive.
inline code_set reference_model(const disc::sim::scene& s, const disc::sim::voxel_coder& c) {
  code_set out;
  for (std::size_t i = 0; i < s.primitives.size(); ++i)
    sample(s.primitives[i], [&](const double p[3]) {
      for (std::size_t j = 0; j < s.primitives.size(); ++j)
        if (j != i && inside_of(s.primitives[j], p)) return;
      disc::voxel_key k;
      const disc::vec3f f{float(p[0]), float(p[1]), float(p[2])};
      REQUIRE(disc::voxel_of(f, c.voxel_size, k) == disc::voxel_status::ok);
      out.insert(c.code(c.index(k), s.primitives[i].instance));
    });
  return out;
}

/// A floor, a wall, a table (top and four legs) on the floor, a box against the wall, a
/// cylinder on the table and a floating sphere, on a 1 cm grid, for 10 cm voxels.
inline disc::sim::scene room() {
  std::vector<prim> p{make_prim({0, 0, -0.1f}, {2, 2, 0}, 1), make_prim({0, 1.9f, 0}, {2, 2, 1}, 2),
                      make_prim({0.52f, 0.33f, 0.7f}, {1.28f, 0.97f, 0.75f}, 3)};
  for (float x : {0.55f, 1.2f})
    for (float y : {0.36f, 0.89f})
      p.push_back(make_prim({x, y, 0}, {x + 0.05f, y + 0.05f, 0.7f}, 3));
  p.push_back(make_prim({1.41f, 1.62f, 0}, {1.83f, 1.9f, 0.47f}, 4));
  p.push_back(make_prim({0.76f, 0.54f, 0.75f}, {0.9f, 0.68f, 1.02f}, 5, shape::cylinder));
  p.push_back(make_prim({1.41f, 0.52f, 1.11f}, {1.65f, 0.76f, 1.35f}, 6, shape::sphere));
  return scene_of(p);
}

}  // namespace sim_coverage_test

TEMPLATE_TEST_CASE("sim coverage: surface model equals dense sampling, contacts hidden",
                   "[sim][coverage]", DISC_TEST_POLICIES) {
  namespace t = sim_coverage_test;
  const auto policy = disc_test::make_policy<TestType>();
  const auto s = t::room();
  disc::sim::coverage_analysis<disc::memory_space_t<TestType>> a(policy, s, {0.1f});
  const auto [model, observed] = t::codes_of(policy, a);
  CHECK(observed.empty());
  const auto ref = t::reference_model(s, a.coder());
  std::vector<std::uint64_t> only_lib, only_ref;
  std::set_difference(model.begin(), model.end(), ref.begin(), ref.end(),
                      std::back_inserter(only_lib));
  std::set_difference(ref.begin(), ref.end(), model.begin(), model.end(),
                      std::back_inserter(only_ref));
  CHECK(only_lib.empty());
  CHECK(only_ref.empty());
  // Contacts hid something: each primitive alone has more exposed voxels (codes of its own
  // grid, recoded into the room's).
  t::code_set alone;
  for (const auto& p : s.primitives) {
    auto one = t::scene_of({p});
    one.instances.resize(s.instances.size());
    disc::sim::coverage_analysis<disc::memory_space_t<TestType>> b(policy, one, {0.1f});
    const auto& bc = b.coder();
    for (std::uint64_t code : t::codes_of(policy, b).first) {
      const auto k = bc.coordinates(code / bc.radix);
      alone.insert(a.coder().code(a.coder().index(k.x, k.y, k.z), p.instance));
    }
  }
  CHECK(alone.size() > model.size() + 80);  // 1612 and 1521 when written
  CHECK(std::includes(alone.begin(), alone.end(), model.begin(), model.end()));
  const auto r = a.report(policy);
  CHECK(r.surface_total == model.size());
  CHECK(r.observed_total == 0);
  CHECK(r.fraction(4) == 0.0);
}

TEMPLATE_TEST_CASE("sim coverage: a box from one pose sees exactly its three facing sides",
                   "[sim][coverage]", DISC_TEST_POLICIES) {
  namespace t = sim_coverage_test;
  const auto policy = disc_test::make_policy<TestType>();
  const auto s = t::scene_of({t::make_prim({1.02f, 2.03f, 0.51f}, {1.58f, 2.47f, 0.89f}, 1)});
  disc::sim::coverage_analysis<disc::memory_space_t<TestType>> a(policy, s, {0.1f});
  a.observe(policy, t::vga(), t::look_at({0.0f, 1.0f, 1.9f}, {1.3f, 2.25f, 0.7f}));
  const auto [model, observed] = t::codes_of(policy, a);
  const int lo[3] = {10, 20, 5}, hi[3] = {15, 24, 8};
  const auto on_boundary = [&](int i, int j, int k) {
    return i == lo[0] || i == hi[0] || j == lo[1] || j == hi[1] || k == lo[2] || k == hi[2];
  };
  const auto facing = [&](int i, int j, int k) {
    return i == lo[0] || j == lo[1] || k == hi[2];
  };
  CHECK(model == t::cells(a.coder(), lo, hi, 1, on_boundary));
  CHECK(observed == t::cells(a.coder(), lo, hi, 1, facing));
  const auto r = a.report(policy);
  CHECK(r.surface[1] == 96);  // 6 x 5 x 4 cells less the 4 x 3 x 2 inside
  CHECK(r.observed[1] == 60);
  CHECK(r.fraction(1) == 0.625);
  CHECK(r.unmatched_hits == 0);
  CHECK(r.rays == 640u * 480u);
  CHECK(r.poses == 1);
}

TEMPLATE_TEST_CASE("sim coverage: a camera inside an object sees through it", "[sim][coverage]",
                   DISC_TEST_POLICIES) {
  namespace t = sim_coverage_test;
  const auto policy = disc_test::make_policy<TestType>();
  const auto s = t::scene_of({t::make_prim({-1, -1, -1}, {1, 1, 1}, 1),
                              t::make_prim({3.03f, -0.47f, -0.38f}, {3.61f, 0.53f, 0.41f}, 2)});
  disc::sim::coverage_config c{0.1f, 2};
  disc::sim::coverage_analysis<disc::memory_space_t<TestType>> a(policy, s, c);
  a.observe(policy, t::vga(), t::look_at({0, 0, 0}, {1, 0, 0}));
  const auto [model, observed] = t::codes_of(policy, a);
  const int lo[3] = {30, -5, -4}, hi[3] = {30, 5, 4};  // the -x face of the far box
  CHECK(observed == t::cells(a.coder(), lo, hi, 2, [](int, int, int) { return true; }));
  const auto r = a.report(policy);
  CHECK(r.observed[1] == 0);
  CHECK(r.surface[1] == 21u * 21u * 21u - 19u * 19u * 19u);  // cells -10..10: the max faces
                                                             // own cell 10
  CHECK(r.rays == 320u * 240u);
  // Beyond max_depth nothing counts.
  c.max_depth = 3.0f;
  CHECK(disc::sim::measure_coverage(policy, s, t::vga(), {t::look_at({0, 0, 0}, {1, 0, 0})}, c)
            .observed_total
        == 0);
}

TEMPLATE_TEST_CASE("sim coverage: empty scene", "[sim][coverage]", DISC_TEST_POLICIES) {
  namespace t = sim_coverage_test;
  const auto policy = disc_test::make_policy<TestType>();
  const auto r = disc::sim::measure_coverage(policy, disc::sim::scene{}, t::vga(),
                                             {t::look_at({0, 0, 0}, {1, 0, 0})});
  CHECK(r.surface_total == 0);
  CHECK(r.observed_total == 0);
  CHECK(r.total_fraction() == 0.0);
  CHECK(r.surface.size() == 1);
  CHECK(r.fraction(7) == 0.0);
  CHECK(r.poses == 1);
}

TEMPLATE_TEST_CASE("sim coverage: a generated scene's hits all land in the model",
                   "[sim][coverage]", DISC_TEST_POLICIES) {
  namespace t = sim_coverage_test;
  const auto policy = disc_test::make_policy<TestType>();
  const auto s = disc::sim::generate_scene({1, 2, 8, 3});
  const auto traj = disc::sim::make_trajectory(s);
  std::vector<Eigen::Matrix4f> poses;
  for (std::size_t i = 0; i < traj.poses.size(); i += 15)
    poses.push_back(traj.poses[i]);
  const disc::pinhole_camera cam{100.0f, 100.0f, 63.5f, 47.5f, 128, 96};
  const disc::sim::coverage_config c{0.025f, 1, 0.3f, 10.0f};
  const auto r = disc::sim::measure_coverage(policy, s, cam, poses, c);
  CHECK(r.unmatched_hits == 0);
  CHECK(r.observed_total > 0);
  CHECK(r.observed_total <= r.surface_total);
  for (std::size_t id = 1; id < r.surface.size(); ++id)
    CHECK(r.observed[id] <= r.surface[id]);
  // Every rendered pixel's back-projected point lies within one voxel of an observed voxel of
  // its instance.
  disc::sim::coverage_analysis<disc::memory_space_t<TestType>> a(policy, s, c);
  a.observe(policy, cam, poses[1]);
  const auto [model, observed] = t::codes_of(policy, a);
  const auto rs = disc::sim::make_render_scene(policy, s);
  const auto f = disc::sim::render(policy, rs, cam, poses[1]);
  const auto depth = disc::to_host(policy, f.depth);
  const auto inst = disc::to_host(policy, f.instance);
  const auto pose = disc::to_rigid_transform(poses[1], "test");
  std::size_t checked = 0;
  for (int v = 0; v < cam.height; v += 7)
    for (int u = 0; u < cam.width; u += 7) {
      const std::size_t i = std::size_t(v) * cam.width + u;
      if (inst[i] == 0 || depth[i] < 0.3f || depth[i] > 10.0f) continue;
      disc::voxel_key k;
      REQUIRE(disc::voxel_of(pose.apply(cam.unproject(float(u), float(v), depth[i])), 0.025f, k)
              == disc::voxel_status::ok);
      bool near = false;
      for (int n = 0; n < 27 && !near; ++n)
        near = observed.count(a.coder().code(
            a.coder().index(k.x() + n % 3 - 1, k.y() + n / 3 % 3 - 1, k.z() + n / 9 - 1), inst[i]));
      CHECK(near);
      ++checked;
    }
  CHECK(checked > 100);
#if DISC_HAS_CUDA
  if constexpr (disc::is_cuda_policy_v<TestType>) {
    const auto h = disc::sim::measure_coverage(disc::host{}, s, cam, poses, c);
    CHECK(h.surface == r.surface);
    CHECK(h.observed == r.observed);
  }
#endif
}

TEMPLATE_TEST_CASE("sim coverage: errors", "[sim][coverage]", DISC_TEST_POLICIES) {
  namespace t = sim_coverage_test;
  const auto policy = disc_test::make_policy<TestType>();
  using A = disc::sim::coverage_analysis<disc::memory_space_t<TestType>>;
  const auto s = t::scene_of({t::make_prim({0, 0, 0}, {1, 1, 1}, 1)});
  disc_test::require_disc_error([&] { A(policy, s, {0.0f}); }, "coverage_analysis: voxel size");
  disc_test::require_disc_error([&] { A(policy, s, {NAN}); }, "voxel size");
  disc_test::require_disc_error([&] { A(policy, s, {0.1f, 0}); }, "stride");
  disc_test::require_disc_error([&] { A(policy, s, {0.1f, 65}); }, "stride");
  disc_test::require_disc_error([&] { A(policy, s, {0.1f, 1, 2.0f, 1.0f}); }, "depth range");
  disc_test::require_disc_error([&] { A(policy, s, {0.1f, 1, -1.0f}); }, "depth range");
  disc_test::require_disc_error(
      [&] {
        A(policy, t::scene_of({t::make_prim({0, 0, 0}, {1, 1, 1}, 0)}), {0.1f});
      },
      "instance id 0");
  disc_test::require_disc_error(
      [&] {
        A(policy, t::scene_of({t::make_prim({0, 0, 0}, {30000, 1, 1}, 1)}), {0.025f});
      },
      "voxel_key range");
  A a(policy, s, {0.1f});
  disc_test::require_disc_error(
      [&] {
        a.observe(policy, {0, 0, 0, 0, 0, 0}, Eigen::Matrix4f::Identity());
      },
      "observe");
  Eigen::Matrix4f bad = Eigen::Matrix4f::Identity();
  bad(0, 0) = 2;
  disc_test::require_disc_error([&] { a.observe(policy, t::vga(), bad); }, "observe");
}

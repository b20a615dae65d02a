// disc::dbscan against the textbook O(n^2) algorithm, on every backend of the binary.
#include "../support/test_support.hpp"

#include <disc/cluster.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace cluster_dbscan_test {

using disc::vec3f;

/// The neighbour predicate as documented: float differences, double squares, distance == eps in.
bool near(vec3f p, vec3f q, float eps) {
  const float dx = p.x - q.x, dy = p.y - q.y, dz = p.z - q.z;
  const double d2 = (double(dx) * dx + double(dy) * dy) + double(dz) * dz;
  return d2 <= double(eps) * double(eps);
}

struct reference {
  std::vector<std::int32_t> labels;
  std::vector<std::uint8_t> core;
  std::vector<std::int32_t> cluster_count;  // per segment
};

std::size_t root(std::vector<std::size_t>& parent, std::size_t x) {
  while (parent[x] != x)
    x = parent[x] = parent[parent[x]];
  return x;
}

/// Textbook DBSCAN of points[b, e): O(n^2) neighbour tests, components of core points numbered
/// by their smallest index, borders to the smallest neighbouring cluster id.
void reference_segment(const std::vector<vec3f>& pts, std::size_t b, std::size_t e, float eps,
                       int min_points, reference& out) {
  for (std::size_t i = b; i < e; ++i) {
    int count = 0;
    for (std::size_t k = b; k < e; ++k)
      count += near(pts[i], pts[k], eps) ? 1 : 0;
    out.core[i] = count >= min_points ? 1 : 0;
  }
  std::vector<std::size_t> parent(e - b);
  std::iota(parent.begin(), parent.end(), std::size_t{0});
  for (std::size_t i = b; i < e; ++i)
    for (std::size_t k = i + 1; k < e; ++k)
      if (out.core[i] && out.core[k] && near(pts[i], pts[k], eps)) {
        std::size_t a = root(parent, i - b), c = root(parent, k - b);
        parent[std::max(a, c)] = std::min(a, c);
      }
  std::vector<std::int32_t> id(e - b, -1);
  std::int32_t clusters = 0;
  for (std::size_t i = b; i < e; ++i)
    if (out.core[i]) {
      std::size_t r = root(parent, i - b);
      if (id[r] < 0) id[r] = clusters++;
      out.labels[i] = id[r];
    }
  for (std::size_t i = b; i < e; ++i) {
    if (out.core[i]) continue;
    std::int32_t best = -1;
    for (std::size_t k = b; k < e; ++k)
      if (out.core[k] && near(pts[i], pts[k], eps) && (best < 0 || out.labels[k] < best))
        best = out.labels[k];
    out.labels[i] = best;
  }
  out.cluster_count.push_back(clusters);
}

reference brute_force(const std::vector<vec3f>& pts, const std::vector<std::uint32_t>& offsets,
                      float eps, int min_points) {
  reference out{
      std::vector<std::int32_t>(pts.size(), -1), std::vector<std::uint8_t>(pts.size(), 0), {}};
  for (std::size_t s = 0; s + 1 < offsets.size(); ++s)
    reference_segment(pts, offsets[s], offsets[s + 1], eps, min_points, out);
  return out;
}

/// The per-segment summary from reference labels: every cluster's points, the largest cluster
/// (ties: the smaller id; -1 without any) with its points, and the drop rule.
struct reference_summary {
  std::vector<std::int32_t> cluster_points, kept_cluster, kept_points;
  std::vector<std::uint8_t> dropped;
};

reference_summary summarise(const reference& r, const std::vector<std::uint32_t>& offsets,
                            double min_keep_fraction) {
  reference_summary out;
  for (std::size_t s = 0; s + 1 < offsets.size(); ++s) {
    std::vector<std::int32_t> size(static_cast<std::size_t>(r.cluster_count[s]), 0);
    for (std::size_t i = offsets[s]; i < offsets[s + 1]; ++i)
      if (r.labels[i] >= 0) ++size[static_cast<std::size_t>(r.labels[i])];
    std::int32_t kept = -1, points = 0;
    for (std::size_t c = 0; c < size.size(); ++c)
      if (size[c] > points) kept = static_cast<std::int32_t>(c), points = size[c];
    out.cluster_points.insert(out.cluster_points.end(), size.begin(), size.end());
    out.kept_cluster.push_back(kept);
    out.kept_points.push_back(points);
    out.dropped.push_back(
        kept < 0 || double(points) <= min_keep_fraction * double(offsets[s + 1] - offsets[s]));
  }
  return out;
}

/// Runs dbscan and requires labels, core flags, cluster counts and the per-segment summary
/// identical to the reference.
template <class P>
disc::dbscan_result<disc::memory_space_t<P>> check(const P& policy, const std::vector<vec3f>& pts,
                                                   const std::vector<std::uint32_t>& offsets,
                                                   float eps, int min_points,
                                                   disc::dbscan_options options = {}) {
  auto want = brute_force(pts, offsets, eps, min_points);
  auto got = disc::dbscan(policy, disc_test::on(policy, pts), disc_test::on(policy, offsets), eps,
                          min_points, options);
  auto labels = disc::to_host(policy, got.labels);
  auto core = disc::to_host(policy, got.core);
  std::size_t bad_core = 0, bad_label = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    bad_core += core[i] != want.core[i];
    if (labels[i] != want.labels[i] && bad_label++ == 0) {
      // Say enough about the first mismatch to reproduce it: the point and its core neighbours.
      std::ostringstream near_cores;
      for (std::size_t k = 0; k < pts.size(); ++k)
        if (want.core[k] && near(pts[i], pts[k], eps))
          near_cores << ' ' << k << ':' << want.labels[k] << '/' << labels[k];
      UNSCOPED_INFO("point " << i << " core " << int(want.core[i]) << " label " << labels[i]
                             << " want " << want.labels[i]
                             << "; cores within eps (want/got):" << near_cores.str());
    }
  }
  CHECK(bad_core == 0);
  CHECK(bad_label == 0);
  CHECK(disc::to_host(policy, got.cluster_count) == want.cluster_count);
  std::size_t total = 0;
  for (auto c : want.cluster_count)
    total += static_cast<std::size_t>(c);
  CHECK(got.total_clusters == total);
  const reference_summary sum = summarise(want, offsets, options.min_keep_fraction);
  CHECK(disc::to_host(policy, got.cluster_points) == sum.cluster_points);
  CHECK(disc::to_host(policy, got.kept_cluster) == sum.kept_cluster);
  CHECK(disc::to_host(policy, got.kept_points) == sum.kept_points);
  CHECK(disc::to_host(policy, got.dropped) == sum.dropped);
  // The unchecked overload (offsets trusted, not copied to the host) gives the same result.
  auto pv = disc_test::on(policy, pts);
  auto ov = disc_test::on(policy, offsets);
  const auto fast =
      disc::dbscan(policy, disc::unchecked, disc::view<const vec3f>(pv.view()),
                   disc::view<const std::uint32_t>(ov.view()), eps, min_points, options);
  CHECK(disc::to_host(policy, fast.labels) == labels);
  CHECK(disc::to_host(policy, fast.core) == core);
  CHECK(disc::to_host(policy, fast.kept_cluster) == disc::to_host(policy, got.kept_cluster));
  CHECK(disc::to_host(policy, fast.dropped) == disc::to_host(policy, got.dropped));
  CHECK(fast.total_clusters == got.total_clusters);
  return got;
}

std::vector<vec3f> uniform(std::size_t n, std::uint64_t seed, float extent) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> d(0.0f, extent);
  std::vector<vec3f> out(n);
  for (auto& p : out)
    p = {d(rng), d(rng), d(rng)};
  return out;
}

std::vector<vec3f> blobs(std::size_t n, std::size_t k, float sigma, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> centre(-1.0f, 1.0f);
  std::normal_distribution<float> d(0.0f, sigma);
  std::vector<vec3f> centres(k), out(n);
  for (auto& c : centres)
    c = {centre(rng), centre(rng), centre(rng)};
  for (std::size_t i = 0; i < n; ++i) {
    vec3f c = centres[i % k];
    out[i] = {c.x + d(rng), c.y + d(rng), c.z + d(rng)};
  }
  return out;
}

std::vector<std::uint32_t> one_segment(const std::vector<vec3f>& pts) {
  return {0, static_cast<std::uint32_t>(pts.size())};
}

/// Depth-frame-like segments: a jittered grid on a plane in each segment, cut into strips by
/// gaps wider than eps and joined again by a few one-point-wide bridges, over a few noise
/// points. Strip, bridge and gap choices vary with the seed, so some segments have one large
/// component (skipped by the union's vote) and others several of similar size.
std::vector<vec3f> strips(std::uint64_t seed, std::vector<std::uint32_t>& offsets) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<vec3f> pts;
  offsets = {0};
  for (int s = 0; s < 7; ++s) {
    const int strips_n = 1 + static_cast<int>(u(rng) * 4),
              side = 24 + static_cast<int>(u(rng) * 16);
    const float z = 0.05f * static_cast<float>(s % 3);  // segments overlap in space
    for (int strip = 0; strip < strips_n; ++strip) {
      const float y0 = 0.6f * static_cast<float>(strip);  // 0.6 - 0.02 * side: gaps > eps
      for (int i = 0; i < side; ++i)
        for (int k = 0; k < side / 2; ++k)
          pts.push_back({0.02f * i + 0.004f * u(rng), y0 + 0.02f * k + 0.004f * u(rng), z});
      if (strip + 1 < strips_n && u(rng) < 0.6f) {  // a bridge to the next strip
        const float x = 0.02f * static_cast<float>(side) * u(rng);
        for (float y = y0 + 0.02f * (side / 2); y < y0 + 0.6f; y += 0.02f)
          pts.push_back({x, y, z});
      }
    }
    for (int i = 0; i < 40; ++i)
      pts.push_back({2.0f * u(rng), 2.4f * u(rng), z + 0.5f * u(rng)});
    std::shuffle(pts.begin() + offsets.back(), pts.end(), rng);
    offsets.push_back(static_cast<std::uint32_t>(pts.size()));
  }
  offsets.push_back(offsets.back());  // an empty segment last
  return pts;
}

}  // namespace cluster_dbscan_test

using namespace cluster_dbscan_test;

TEMPLATE_TEST_CASE("dbscan matches the O(n^2) reference on random clouds", "[cluster]",
                   DISC_TEST_POLICIES) {
  auto policy = disc_test::make_policy<TestType>();
  SECTION("uniform") {
    auto pts = uniform(4000, 1, 1.0f);
    for (int min_points : {1, 2, 4, 8})
      check(policy, pts, one_segment(pts), 0.06f, min_points);
  }
  SECTION("gaussian blobs") {
    auto pts = blobs(20000, 12, 0.05f, 2);
    check(policy, pts, one_segment(pts), 0.02f, 10);
    check(policy, pts, one_segment(pts), 0.05f, 30);
  }
  SECTION("far from the origin, sparse over a huge extent (two-pass sort)") {
    auto pts = blobs(3000, 6, 0.02f, 3);
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const float shift = (i % 3 == 0) ? -9000.0f : (i % 3 == 1 ? 9000.0f : 0.0f);
      pts[i] = {pts[i].x + shift, pts[i].y - shift, pts[i].z + shift};
    }
    // 0.01 cells over 18 km: ~1.8e6 cells an axis, 63 bits of cells, so 4 segments no longer fit
    // one 64-bit key.
    check(policy, pts, {0, 700, 1400, 2100, 3000}, 0.01f, 5);
  }
}

TEMPLATE_TEST_CASE("dbscan matches the reference on surfaces cut into strips and bridged",
                   "[cluster]", DISC_TEST_POLICIES) {
  auto policy = disc_test::make_policy<TestType>();
  for (std::uint64_t seed : {11u, 12u, 13u}) {
    std::vector<std::uint32_t> offsets;
    const auto pts = strips(seed, offsets);
    check(policy, pts, offsets, 0.05f, 5);
    check(policy, pts, offsets, 0.021f, 3);  // bridges barely hold: chains of eps-near pairs
  }
}

TEST_CASE("dbscan's union rounds agree in both thread layouts", "[cluster]") {
  // The CUDA layout (one thread per point and column) run by host threads: the same components
  // as one thread per point, and as uniting every pair directly.
  disc::host policy;
  std::vector<std::uint32_t> offsets;
  const auto pts = strips(21, offsets);
  const float eps = 0.05f;
  const double eps2 = double(eps) * eps;
  auto p = disc::to_buffer(policy, pts);
  auto off = disc::to_buffer(policy, offsets);
  disc::buffer<std::uint32_t, disc::host_memory> seg(policy, pts.size());
  disc::detail::expand_segments(policy, off.view(), seg.view());
  const auto census =
      disc::detail::census_cells(policy, p.view(), disc::detail::dbscan_cell_side(eps));
  const auto grid = disc::detail::build_grid(
      policy, disc::view<const vec3f>(p.view()), disc::view<const std::uint32_t>(seg.view()),
      offsets.size() - 1, census, disc::detail::dbscan_cell_side(eps));
  disc::buffer<std::uint8_t, disc::host_memory> core(policy, pts.size()),
      sorted(policy, pts.size());
  std::vector<std::vector<std::uint8_t>> flags;
  for (bool per_column : {true, false}) {  // the host layout last: its flags are used below
    disc::detail::dbscan_core_flags(policy, grid.ref(), eps2, 5, core.view(), sorted.view(),
                                    per_column);
    flags.push_back(disc::to_host(policy, core));
    flags.push_back(disc::to_host(policy, sorted));
  }
  CHECK(flags[0] == flags[2]);
  CHECK(flags[1] == flags[3]);
  std::vector<std::vector<std::uint32_t>> parents;
  for (bool per_column : {false, true}) {
    disc::buffer<std::uint32_t, disc::host_memory> parent(policy, pts.size());
    disc::detail::dbscan_unite_cores(policy, grid.ref(), eps2, sorted.view(), off.view(),
                                     parent.view(), per_column);
    parents.push_back(disc::to_host(policy, parent));
  }
  CHECK(parents[0] == parents[1]);
  // Direct: every core pair within eps of one segment, the smallest index as the root.
  const auto c = disc::to_host(policy, core);
  std::vector<std::size_t> want(pts.size());
  std::iota(want.begin(), want.end(), std::size_t{0});
  for (std::size_t s = 0; s + 1 < offsets.size(); ++s)
    for (std::size_t i = offsets[s]; i < offsets[s + 1]; ++i)
      for (std::size_t k = i + 1; k < offsets[s + 1]; ++k)
        if (c[i] && c[k] && near(pts[i], pts[k], eps)) {
          const std::size_t a = root(want, i), b = root(want, k);
          want[std::max(a, b)] = std::min(a, b);
        }
  std::size_t bad = 0;
  for (std::size_t i = 0; i < pts.size(); ++i)
    bad += parents[1][i] != root(want, i);
  CHECK(bad == 0);
  // Border labels in both layouts, from the core labels of the components; at 12 points the
  // strips' edges are borders.
  disc::detail::dbscan_core_flags(policy, grid.ref(), eps2, 12, core.view(), sorted.view());
  flags[0] = disc::to_host(policy, core);
  disc::buffer<std::uint32_t, disc::host_memory> parent(policy, pts.size()),
      rank(policy, pts.size() + 1);
  disc::detail::dbscan_unite_cores(policy, grid.ref(), eps2, sorted.view(), off.view(),
                                   parent.view());
  disc::buffer<std::int32_t, disc::host_memory> cluster_offset(policy, offsets.size());
  std::vector<std::vector<std::int32_t>> labels;
  for (bool per_column : {false, true}) {
    disc::buffer<std::int32_t, disc::host_memory> l(policy, pts.size());
    disc::detail::dbscan_number(policy, parent.view(), core.view(), seg.view(), off.view(),
                                rank.view(), cluster_offset.view(), l.view());
    disc::detail::dbscan_borders(policy, grid.ref(), eps2, sorted.view(), l.view(), per_column);
    labels.push_back(disc::to_host(policy, l));
  }
  CHECK(labels[0] == labels[1]);
  CHECK(std::count_if(labels[0].begin(), labels[0].end(), [](std::int32_t l) { return l >= 0; })
        > std::count(flags[0].begin(), flags[0].end(), std::uint8_t{1}));  // borders were labelled
}

TEMPLATE_TEST_CASE("dbscan boundaries: distance == eps, duplicates, min_points 1", "[cluster]",
                   DISC_TEST_POLICIES) {
  auto policy = disc_test::make_policy<TestType>();
  SECTION("lattice exactly eps apart") {
    std::vector<vec3f> pts;
    for (int x = -5; x < 5; ++x)
      for (int y = 0; y < 6; ++y)
        for (int z = 0; z < 4; ++z)
          pts.push_back({x * 0.25f, y * 0.25f, z * 0.25f});
    auto got = check(policy, pts, one_segment(pts), 0.25f, 7);  // interior points: 6 + itself
    CHECK(disc::to_host(policy, got.cluster_count)[0] == 1);
    auto core = disc::to_host(policy, got.core);
    CHECK(std::count(core.begin(), core.end(), 1) == 8 * 4 * 2);
    check(policy, pts, one_segment(pts), 0.25f, 8);     // nothing is core
    check(policy, pts, one_segment(pts), 0.24999f, 2);  // nothing is a neighbour
    std::vector<vec3f> fine;
    for (int i = 0; i < 200; ++i)
      fine.push_back({(i % 20) * 0.05f, (i / 20) * 0.05f, -1.0f});
    check(policy, fine, one_segment(fine), 0.05f, 3);
  }
  SECTION("duplicates") {
    std::vector<vec3f> pts(1500, vec3f{0.3f, -0.2f, 1.0f});
    auto extra = uniform(300, 4, 0.5f);
    pts.insert(pts.end(), extra.begin(), extra.end());
    auto got = check(policy, pts, one_segment(pts), 0.05f, 1000);
    CHECK(disc::to_host(policy, got.kept_points)[0] >= 1500);
  }
  SECTION("min_points 1: every point is core") {
    auto pts = uniform(2000, 5, 2.0f);
    auto got = check(policy, pts, one_segment(pts), 0.05f, 1);
    auto core = disc::to_host(policy, got.core);
    CHECK(std::count(core.begin(), core.end(), 1) == 2000);
  }
  SECTION("a single cluster") {
    auto pts = blobs(3000, 1, 0.03f, 6);
    auto got = check(policy, pts, one_segment(pts), 0.05f, 3);
    CHECK(got.total_clusters == 1);
  }
}

TEMPLATE_TEST_CASE("dbscan on empty and one-point input", "[cluster]", DISC_TEST_POLICIES) {
  auto policy = disc_test::make_policy<TestType>();
  std::vector<vec3f> none;
  auto empty = disc::dbscan(policy, disc_test::on(policy, none), 0.1f, 3);
  CHECK(empty.labels.size() == 0);
  CHECK(empty.total_clusters == 0);
  CHECK(disc::to_host(policy, empty.dropped) == std::vector<std::uint8_t>{1});
  std::vector<vec3f> one{{1, 2, 3}};
  auto a = disc::dbscan(policy, disc_test::on(policy, one), 0.1f, 1);
  CHECK(disc::to_host(policy, a.labels) == std::vector<std::int32_t>{0});
  CHECK(disc::to_host(policy, a.kept_points) == std::vector<std::int32_t>{1});
  auto b = disc::dbscan(policy, disc_test::on(policy, one), 0.1f, 2);
  CHECK(disc::to_host(policy, b.labels) == std::vector<std::int32_t>{-1});
  CHECK(disc::to_host(policy, b.kept_cluster) == std::vector<std::int32_t>{-1});
  CHECK(disc::to_host(policy, b.dropped) == std::vector<std::uint8_t>{1});
}

TEMPLATE_TEST_CASE("dbscan segments overlap in space but never connect", "[cluster]",
                   DISC_TEST_POLICIES) {
  auto policy = disc_test::make_policy<TestType>();
  auto blob = blobs(2500, 4, 0.04f, 7);
  std::vector<vec3f> pts;
  std::vector<std::uint32_t> offsets{0};
  for (int s = 0; s < 5; ++s) {  // segments 1 and 3 are empty
    if (s % 2 == 0) pts.insert(pts.end(), blob.begin(), blob.end());
    offsets.push_back(static_cast<std::uint32_t>(pts.size()));
  }
  auto got = check(policy, pts, offsets, 0.03f, 6);
  auto alone = disc::dbscan(policy, disc_test::on(policy, blob), 0.03f, 6);
  auto one = disc::to_host(policy, alone.labels);
  auto labels = disc::to_host(policy, got.labels);
  for (std::size_t s : {0u, 2u, 4u}) {
    std::vector<std::int32_t> part(labels.begin() + offsets[s], labels.begin() + offsets[s + 1]);
    CHECK(part == one);
  }
  auto counts = disc::to_host(policy, got.cluster_count);
  auto offs = disc::to_host(policy, got.cluster_offset);
  CHECK(counts[1] == 0);
  CHECK(counts[3] == 0);
  CHECK(offs[5] == static_cast<std::int32_t>(got.total_clusters));
  CHECK(got.total_clusters == 3 * alone.total_clusters);
  auto dropped = disc::to_host(policy, got.dropped);
  CHECK(dropped == std::vector<std::uint8_t>{0, 1, 0, 1, 0});
}

TEMPLATE_TEST_CASE("dbscan keeps the largest cluster; the 0.9 rule at its boundary", "[cluster]",
                   DISC_TEST_POLICIES) {
  auto policy = disc_test::make_policy<TestType>();
  // A run of `k` points 0.01 apart on a line starting at x0 (one cluster for eps 0.015).
  auto run = [](std::vector<vec3f>& out, int k, float x0) {
    for (int i = 0; i < k; ++i)
      out.push_back({x0 + 0.01f * i, 0.0f, 0.0f});
  };
  std::vector<vec3f> pts;
  std::vector<std::uint32_t> offsets{0};
  auto close = [&] {
    offsets.push_back(static_cast<std::uint32_t>(pts.size()));
  };
  run(pts, 9, 0.0f), run(pts, 1, 5.0f), close();   // 9 of 10: 9 <= 0.9 * 10, dropped
  run(pts, 10, 0.0f), close();                     // 10 of 10: kept
  run(pts, 19, 0.0f), run(pts, 1, 5.0f), close();  // 19 of 20: kept
  run(pts, 4, 0.0f), run(pts, 4, 1.0f), close();   // tie: cluster 0 kept, 4 of 8 dropped
  run(pts, 3, 0.0f), run(pts, 6, 1.0f), run(pts, 3, 2.0f), close();  // cluster 1 kept
  disc::dbscan_options options;
  options.min_keep_fraction = 0.9;
  auto got = check(policy, pts, offsets, 0.015f, 2, options);
  CHECK(disc::to_host(policy, got.kept_cluster) == std::vector<std::int32_t>{0, 0, 0, 0, 1});
  CHECK(disc::to_host(policy, got.kept_points) == std::vector<std::int32_t>{9, 10, 19, 4, 6});
  CHECK(disc::to_host(policy, got.dropped) == std::vector<std::uint8_t>{1, 0, 0, 1, 1});
  auto sizes = disc::to_host(policy, got.cluster_points);
  CHECK(sizes == std::vector<std::int32_t>{9, 10, 19, 4, 4, 3, 6, 3});
  auto off =
      disc::dbscan(policy, disc_test::on(policy, pts), disc_test::on(policy, offsets), 0.015f, 2);
  CHECK(disc::to_host(policy, off.dropped) == std::vector<std::uint8_t>{0, 0, 0, 0, 0});
}

TEMPLATE_TEST_CASE("dbscan errors", "[cluster]", DISC_TEST_POLICIES) {
  auto policy = disc_test::make_policy<TestType>();
  auto pts = uniform(100, 8, 1.0f);
  auto d = disc_test::on(policy, pts);
  using disc_test::require_disc_error;
  const float inf = std::numeric_limits<float>::infinity();
  for (float eps : {0.0f, -1.0f, inf, std::nanf("")})
    require_disc_error([&] { disc::dbscan(policy, d, eps, 3); }, "disc::dbscan: eps must be");
  require_disc_error([&] { disc::dbscan(policy, d, 0.1f, 0); }, "min_points must be >= 1");
  auto bad_offsets = [&](std::vector<std::uint32_t> o, const char* what) {
    require_disc_error([&] { disc::dbscan(policy, d, disc_test::on(policy, o), 0.1f, 3); }, what);
  };
  bad_offsets({}, "need n_segments + 1 entries");
  bad_offsets({1, 100}, "segment offsets[0] must be 0");
  bad_offsets({0, 60, 50, 100}, "nondecreasing, but entry 2 is 50");
  bad_offsets({0, 99}, "must end at the element count 100");
  {  // unchecked: no offsets at all is still an error, and so is a bad point
    const disc::view<const vec3f> pv(d.view());
    auto none = disc_test::on(policy, std::vector<std::uint32_t>{});
    require_disc_error(
        [&] {
          disc::dbscan(policy, disc::unchecked, pv, disc::view<const std::uint32_t>(none.view()),
                       0.1f, 3);
        },
        "disc::dbscan: segment offsets need n_segments + 1 entries");
    auto one = disc_test::on(policy, std::vector<std::uint32_t>{0, 100});
    require_disc_error(
        [&] {
          disc::dbscan(policy, disc::unchecked, pv, disc::view<const std::uint32_t>(one.view()),
                       0.0f, 3);
        },
        "disc::dbscan: eps must be");
  }
  disc::dbscan_options options;
  options.min_keep_fraction = 1.5;
  require_disc_error([&] { disc::dbscan(policy, d, 0.1f, 3, options); }, "min_keep_fraction");
  auto with = [&](vec3f p) {
    auto q = pts;
    q[42] = p;
    return disc_test::on(policy, q);
  };
  auto nan_pts = with({0, std::nanf(""), 0});
  require_disc_error([&] { disc::dbscan(policy, nan_pts, 0.1f, 3); }, "point 42 is not finite");
  auto far_pts = with({1e9f, 0, 0});
  require_disc_error([&] { disc::dbscan(policy, far_pts, 0.05f, 3); },
                     "point 42 lies outside the grid's key range");
}

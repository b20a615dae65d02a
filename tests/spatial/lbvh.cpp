// disc::lbvh against brute force on seeded scenes: overlap queries, self overlaps, k nearest,
// refit, the device-callable traversal and bad input, on every backend of the binary.
#include "../support/test_support.hpp"

#include <disc/spatial.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <utility>
#include <vector>

namespace spatial_lbvh_test {

enum class scene { uniform, clustered, identical, nested, touching, flat, huge, tiny };
inline const char* name(scene s) {
  const char* names[] = {"uniform",  "clustered", "identical", "nested",
                         "touching", "flat",      "huge",      "tiny"};
  return names[static_cast<int>(s)];
}

/// n boxes of a scene, from a fixed seed.
template <class T>
std::vector<disc::aabb<T>> make_scene(scene s, std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<disc::aabb<T>> out(n);
  std::vector<disc::vec3<double>> clusters(8);
  for (auto& c : clusters)
    c = {100 * u(rng), 100 * u(rng), 100 * u(rng)};
  const auto side = static_cast<std::size_t>(std::ceil(std::cbrt(static_cast<double>(n)))) + 1;
  for (std::size_t i = 0; i < n; ++i) {
    double c[3], h[3];
    for (int a = 0; a < 3; ++a) {
      c[a] = 100 * u(rng);
      h[a] = 2 * u(rng);
    }
    if (s == scene::clustered) {
      const auto& k = clusters[i % clusters.size()];
      const double kc[3] = {k.x, k.y, k.z};
      for (int a = 0; a < 3; ++a) {
        c[a] = kc[a] + g(rng);
        h[a] = 0.5 * u(rng);
      }
    } else if (s == scene::identical) {
      for (int a = 0; a < 3; ++a) {
        c[a] = 3 + a;
        h[a] = 1;
      }
    } else if (s == scene::nested) {
      for (int a = 0; a < 3; ++a) {
        c[a] = 0;
        h[a] = 0.01 * static_cast<double>(i + 1);
      }
    } else if (s == scene::touching) {  // unit cubes on a grid: neighbours share faces
      const std::size_t p[3] = {i % side, (i / side) % side, i / (side * side)};
      for (int a = 0; a < 3; ++a) {
        c[a] = static_cast<double>(p[a]) + 0.5;
        h[a] = 0.5;
      }
    } else if (s == scene::flat) {  // flat in one axis (a third also point-like)
      h[i % 3] = 0;
      if (i % 3 == 0) h[0] = h[1] = h[2] = 0;
    }
    const double scale = s == scene::huge ? 1e25 : (s == scene::tiny ? 1e-25 : 1.0);
    out[i] = {{static_cast<T>((c[0] - h[0]) * scale), static_cast<T>((c[1] - h[1]) * scale),
               static_cast<T>((c[2] - h[2]) * scale)},
              {static_cast<T>((c[0] + h[0]) * scale), static_cast<T>((c[1] + h[1]) * scale),
               static_cast<T>((c[2] + h[2]) * scale)}};
  }
  return out;
}

/// CSR of a brute-force O(N x M) overlap search.
struct csr {
  std::vector<std::size_t> offsets{0};
  std::vector<std::uint32_t> indices;
};
template <class T>
csr brute_overlaps(const std::vector<disc::aabb<T>>& boxes,
                   const std::vector<disc::aabb<T>>& queries, T margin) {
  csr out;
  for (const auto& q : queries) {
    const auto g = disc::inflate(q, margin);
    for (std::size_t i = 0; i < boxes.size(); ++i)
      if (disc::intersects(boxes[i], g)) out.indices.push_back(static_cast<std::uint32_t>(i));
    out.offsets.push_back(out.indices.size());
  }
  return out;
}

/// Self pairs by sort-and-sweep on x (an independent algorithm, fast enough for 10^5 boxes),
/// with the exact predicate of lbvh::self_overlaps: box j intersects box i grown by margin, i < j.
template <class T>
std::vector<disc::index_pair> sweep_pairs(const std::vector<disc::aabb<T>>& boxes, T margin) {
  std::vector<std::uint32_t> order(boxes.size());
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(),
            [&](auto a, auto b) { return boxes[a].min.x < boxes[b].min.x; });
  std::vector<disc::index_pair> out;
  for (std::size_t a = 0; a < order.size(); ++a) {
    const auto& bi = boxes[order[a]];
    const double reach = static_cast<double>(bi.max.x) + 2.0 * static_cast<double>(margin)
                         + 1e-6 * (std::abs(static_cast<double>(bi.max.x)) + 1e-30);
    for (std::size_t b = a + 1; b < order.size(); ++b) {
      if (static_cast<double>(boxes[order[b]].min.x) > reach) break;
      const auto i = std::min(order[a], order[b]), j = std::max(order[a], order[b]);
      if (disc::intersects(boxes[j], disc::inflate(boxes[i], margin))) out.push_back({i, j});
    }
  }
  std::sort(out.begin(), out.end(), [](auto x, auto y) {
    return x.first != y.first ? x.first < y.first : x.second < y.second;
  });
  return out;
}

/// The k nearest by sorting all (squared distance, index) pairs.
template <class T>
void brute_nearest(const std::vector<disc::aabb<T>>& boxes,
                   const std::vector<disc::vec3<T>>& points, std::size_t k,
                   std::vector<std::uint32_t>& idx, std::vector<T>& dist) {
  k = std::min(k, boxes.size());
  idx.clear();
  dist.clear();
  std::vector<std::pair<T, std::uint32_t>> all(boxes.size());
  for (const auto& p : points) {
    for (std::size_t i = 0; i < boxes.size(); ++i)
      all[i] = {disc::distance_squared(boxes[i], p), static_cast<std::uint32_t>(i)};
    std::partial_sort(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(k), all.end());
    for (std::size_t j = 0; j < k; ++j) {
      dist.push_back(all[j].first);
      idx.push_back(all[j].second);
    }
  }
}

template <class T, class P>
void check_overlaps(const P& policy, const std::vector<disc::aabb<T>>& boxes,
                    const std::vector<disc::aabb<T>>& queries, T margin) {
  auto dev_boxes = disc::to_buffer(policy, boxes);
  disc::lbvh<T, disc::memory_space_t<P>> tree(policy, dev_boxes);
  REQUIRE(tree.size() == boxes.size());
  auto got = tree.query_overlaps(policy, disc::to_buffer(policy, queries), margin);
  const auto want = brute_overlaps(boxes, queries, margin);
  REQUIRE(got.queries() == queries.size());
  REQUIRE(disc::to_host(policy, got.offsets) == want.offsets);
  REQUIRE(disc::to_host(policy, got.indices) == want.indices);
}

template <class T, class P>
void check_self(const P& policy, const std::vector<disc::aabb<T>>& boxes, T margin) {
  disc::lbvh<T, disc::memory_space_t<P>> tree(policy, disc::to_buffer(policy, boxes));
  const auto got = disc::to_host(policy, tree.self_overlaps(policy, margin));
  const auto want = sweep_pairs(boxes, margin);
  REQUIRE(got.size() == want.size());
  REQUIRE(got == want);
}

template <class T, class P>
void check_nearest(const P& policy, const std::vector<disc::aabb<T>>& boxes,
                   const std::vector<disc::vec3<T>>& points, std::size_t k) {
  disc::lbvh<T, disc::memory_space_t<P>> tree(policy, disc::to_buffer(policy, boxes));
  auto got = tree.query_nearest(policy, disc::to_buffer(policy, points), k);
  std::vector<std::uint32_t> idx;
  std::vector<T> dist;
  brute_nearest(boxes, points, k, idx, dist);
  REQUIRE(got.k == std::min(k, boxes.size()));
  REQUIRE(disc::to_host(policy, got.indices) == idx);
  REQUIRE(disc::to_host(policy, got.distances) == dist);
}

template <class T>
std::vector<disc::vec3<T>> random_points(std::size_t n, std::uint64_t seed, double lo, double hi) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  std::vector<disc::vec3<T>> out(n);
  for (auto& p : out)
    p = {static_cast<T>(u(rng)), static_cast<T>(u(rng)), static_cast<T>(u(rng))};
  return out;
}

const scene all_scenes[] = {scene::uniform,  scene::clustered, scene::identical, scene::nested,
                            scene::touching, scene::flat,      scene::huge,      scene::tiny};

}  // namespace spatial_lbvh_test

using namespace spatial_lbvh_test;

TEMPLATE_TEST_CASE("lbvh overlap queries match brute force on every scene", "[spatial]",
                   DISC_TEST_POLICIES) {
  auto policy = disc_test::make_policy<TestType>();
  for (scene s : all_scenes) {
    for (std::size_t n : {0, 1, 2, 3, 10, 1000}) {
      CAPTURE(name(s), n);
      const auto boxes = make_scene<float>(s, n, 11 + n);
      auto queries = make_scene<float>(s, 200, 99);
      const auto extra = make_scene<float>(scene::uniform, 50, 7);
      queries.insert(queries.end(), extra.begin(), extra.end());
      const float unit = s == scene::huge ? 1e25f : (s == scene::tiny ? 1e-25f : 1.0f);
      check_overlaps<float>(policy, boxes, queries, 0.0f);
      check_overlaps<float>(policy, boxes, queries, 0.75f * unit);
    }
  }
}

TEMPLATE_TEST_CASE("lbvh overlap queries on 10^5 boxes, float and double", "[spatial]",
                   DISC_TEST_POLICIES) {
  auto policy = disc_test::make_policy<TestType>();
  for (scene s : {scene::uniform, scene::clustered, scene::touching, scene::flat}) {
    CAPTURE(name(s));
    check_overlaps<float>(policy, make_scene<float>(s, 100'000, 5), make_scene<float>(s, 500, 6),
                          0.25f);
    check_overlaps<double>(policy, make_scene<double>(s, 100'000, 5), make_scene<double>(s, 500, 6),
                           0.25);
  }
}

TEMPLATE_TEST_CASE("lbvh self overlaps match a sweep", "[spatial]", DISC_TEST_POLICIES) {
  auto policy = disc_test::make_policy<TestType>();
  for (scene s : all_scenes) {
    for (std::size_t n : {0, 1, 2, 10, 1000}) {
      CAPTURE(name(s), n);
      const auto boxes = make_scene<float>(s, n, 3 + n);
      const float unit = s == scene::huge ? 1e25f : (s == scene::tiny ? 1e-25f : 1.0f);
      check_self<float>(policy, boxes, 0.0f);
      check_self<float>(policy, boxes, 0.5f * unit);
    }
  }
  // 10^5 boxes (the sweep reference dominates the run time, so one scene per type).
  check_self<float>(policy, make_scene<float>(scene::uniform, 100'000, 21), 0.0f);
  check_self<double>(policy, make_scene<double>(scene::touching, 100'000, 21), 0.1);
}

TEMPLATE_TEST_CASE("lbvh nearest matches a sorted brute force, ties to the smaller index",
                   "[spatial]", DISC_TEST_POLICIES) {
  auto policy = disc_test::make_policy<TestType>();
  for (scene s : all_scenes) {
    for (std::size_t n : {0, 1, 2, 10, 1000}) {
      CAPTURE(name(s), n);
      const double unit = s == scene::huge ? 1e25 : (s == scene::tiny ? 1e-25 : 1.0);
      const auto boxes = make_scene<float>(s, n, 17 + n);
      const auto points = random_points<float>(100, 5, -10 * unit, 110 * unit);
      for (std::size_t k : {1, 4, 16}) {
        CAPTURE(k);
        check_nearest<float>(policy, boxes, points, k);
      }
    }
  }
  // Integer points among unit cubes: many exactly equal distances.
  std::vector<disc::vec3<double>> grid_points;
  for (int i = 0; i < 64; ++i)
    grid_points.push_back({double(i % 4), double((i / 4) % 4), double(i / 16)});
  check_nearest<double>(policy, make_scene<double>(scene::touching, 200, 1), grid_points, 9);
  check_nearest<double>(policy, make_scene<double>(scene::uniform, 100'000, 2),
                        random_points<double>(300, 3, 0, 100), 8);
  // k above the tree's size returns every box.
  check_nearest<float>(policy, make_scene<float>(scene::uniform, 5, 4),
                       random_points<float>(10, 4, 0, 100), 20);
}

TEMPLATE_TEST_CASE("lbvh refit after moving boxes and rebuild with reused capacity", "[spatial]",
                   DISC_TEST_POLICIES) {
  auto policy = disc_test::make_policy<TestType>();
  using M = disc::memory_space_t<TestType>;
  auto boxes = make_scene<float>(scene::uniform, 3000, 8);
  const auto queries = make_scene<float>(scene::uniform, 300, 9);
  disc::lbvh<float, M> tree(policy, disc::to_buffer(policy, boxes));
  std::mt19937_64 rng(10);
  std::uniform_real_distribution<float> jitter(-20.0f, 20.0f);
  for (auto& b : boxes) {
    const float d[3] = {jitter(rng), jitter(rng), jitter(rng)};
    b = {{b.min.x + d[0], b.min.y + d[1], b.min.z + d[2]},
         {b.max.x + d[0], b.max.y + d[1], b.max.z + 2 * std::abs(d[2])}};
  }
  tree.refit(policy, disc::to_buffer(policy, boxes));
  const auto want = brute_overlaps(boxes, queries, 0.5f);
  auto got = tree.query_overlaps(policy, disc::to_buffer(policy, queries), 0.5f);
  REQUIRE(disc::to_host(policy, got.indices) == want.indices);
  REQUIRE(disc::to_host(policy, tree.self_overlaps(policy, 0.0f)) == sweep_pairs(boxes, 0.0f));
  const auto b = tree.bounds();
  for (const auto& x : boxes)
    REQUIRE(disc::contains(b, x));

  // A smaller rebuild reuses the buffers; the result is that of a fresh tree.
  boxes.resize(700);
  tree.build(policy, disc::to_buffer(policy, boxes));
  REQUIRE(tree.size() == 700);
  got = tree.query_overlaps(policy, disc::to_buffer(policy, queries), 0.5f);
  REQUIRE(disc::to_host(policy, got.indices) == brute_overlaps(boxes, queries, 0.5f).indices);
}

TEMPLATE_TEST_CASE("lbvh_ref traverses in user kernels with early exit", "[spatial]",
                   DISC_TEST_POLICIES) {
  auto policy = disc_test::make_policy<TestType>();
  using M = disc::memory_space_t<TestType>;
  const auto boxes = make_scene<float>(scene::clustered, 5000, 12);
  const auto queries = make_scene<float>(scene::clustered, 400, 13);
  disc::lbvh<float, M> tree(policy, disc::to_buffer(policy, boxes));
  auto q = disc::to_buffer(policy, queries);
  disc::buffer<std::uint32_t, M> counts(policy, queries.size()), first(policy, queries.size());
  auto r = tree.ref();
  auto qv = q.view();
  auto cv = counts.view();
  auto fv = first.view();
  disc::for_each_index(policy, queries.size(), [=] DISC_HD(std::size_t i) {
    std::uint32_t c = 0, hit = 0xffffffffu;
    r.for_each_overlap(qv[i], [&](std::uint32_t) { ++c; });
    r.for_each_overlap(qv[i], [&](std::uint32_t j) {
      hit = j;
      return false;  // stop at the first hit
    });
    cv[i] = c;
    fv[i] = hit;
  });
  const auto want = brute_overlaps(boxes, queries, 0.0f);
  const auto c = disc::to_host(policy, counts);
  const auto f = disc::to_host(policy, first);
  for (std::size_t i = 0; i < queries.size(); ++i) {
    const auto lo = want.indices.begin() + static_cast<std::ptrdiff_t>(want.offsets[i]);
    const auto hi = want.indices.begin() + static_cast<std::ptrdiff_t>(want.offsets[i + 1]);
    REQUIRE(c[i] == want.offsets[i + 1] - want.offsets[i]);
    REQUIRE(((lo == hi && f[i] == 0xffffffffu) || std::find(lo, hi, f[i]) != hi));
  }
}

TEMPLATE_TEST_CASE("lbvh_ref traverse_part: the parts make traverse's hits, each once", "[spatial]",
                   DISC_TEST_POLICIES) {
  auto policy = disc_test::make_policy<TestType>();
  using M = disc::memory_space_t<TestType>;
  auto queries = make_scene<float>(scene::uniform, 60, 41);
  queries.push_back({{-1e3f, -1e3f, -1e3f}, {1e3f, 1e3f, 1e3f}});
  auto q = disc::to_buffer(policy, queries);
  // Sizes where a path meets a leaf before `depth` bits (0-3 boxes), odd sizes, one large tree;
  // depths past the small trees' height; the last query holds every box.
  for (const std::size_t n : {0, 1, 2, 3, 17, 1000}) {
    for (const auto s : {scene::uniform, scene::identical, scene::nested}) {
      const auto boxes = make_scene<float>(s, n, 40 + n);
      disc::lbvh<float, M> tree(policy, disc::to_buffer(policy, boxes));
      for (const std::uint32_t depth : {0u, 1u, 3u, 5u, 9u, 12u}) {
        if (depth == 12 && n > 17) continue;  // past the small trees' height; 4096 parts
        CAPTURE(n, name(s), depth);
        const std::uint32_t parts = 1u << depth;
        const std::size_t items = queries.size() * parts;
        disc::buffer<std::uint32_t, M> counts(policy, items);
        auto r = tree.ref();
        auto qv = q.view();
        auto cv = counts.view();
        disc::for_each_index(policy, items, [=] DISC_HD(std::size_t t) {
          std::uint32_t c = 0;
          r.traverse_part(
              static_cast<std::uint32_t>(t % parts), depth,
              [&](const disc::aabb<float>& b) { return disc::intersects(b, qv[t / parts]); },
              [&](std::uint32_t) { ++c; });
          cv[t] = c;
        });
        std::vector<std::uint32_t> offsets = disc::to_host(policy, counts);
        offsets.push_back(0);
        std::exclusive_scan(offsets.begin(), offsets.end(), offsets.begin(), 0u);
        auto off = disc::to_buffer(policy, offsets);
        disc::buffer<std::uint32_t, M> hits(policy, offsets.back());
        auto ov = off.view();
        auto hv = hits.view();
        disc::for_each_index(policy, items, [=] DISC_HD(std::size_t t) {
          std::uint32_t at = ov[t];
          r.traverse_part(
              static_cast<std::uint32_t>(t % parts), depth,
              [&](const disc::aabb<float>& b) { return disc::intersects(b, qv[t / parts]); },
              [&](std::uint32_t i) { hv[at++] = i; });
        });
        const auto got = disc::to_host(policy, hits);
        const auto want = brute_overlaps(boxes, queries, 0.0f);
        for (std::size_t i = 0; i < queries.size(); ++i) {
          std::vector<std::uint32_t> mine(got.begin() + offsets[i * parts],
                                          got.begin() + offsets[(i + 1) * parts]);
          std::sort(mine.begin(), mine.end());
          const std::vector<std::uint32_t> ref(
              want.indices.begin() + static_cast<std::ptrdiff_t>(want.offsets[i]),
              want.indices.begin() + static_cast<std::ptrdiff_t>(want.offsets[i + 1]));
          REQUIRE(mine == ref);
        }
      }
    }
  }
}

TEMPLATE_TEST_CASE("lbvh rejects bad input naming the call and the index", "[spatial]",
                   DISC_TEST_POLICIES) {
  auto policy = disc_test::make_policy<TestType>();
  using M = disc::memory_space_t<TestType>;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  auto boxes = make_scene<float>(scene::uniform, 100, 1);
  disc::lbvh<float, M> tree(policy, disc::to_buffer(policy, boxes));
  auto bad = boxes;
  bad[37].min.y = nan;
  disc_test::require_disc_error([&] { tree.build(policy, disc::to_buffer(policy, bad)); },
                                "disc::lbvh::build: box 37 has a coordinate that is NaN");
  REQUIRE(tree.size() == 100);  // unchanged
  bad = boxes;
  bad[5].max.z = bad[5].min.z - 1;
  bad[64].max.x = bad[64].min.x - 1;
  disc_test::require_disc_error([&] { tree.build(policy, disc::to_buffer(policy, bad)); },
                                "disc::lbvh::build: box 5 has min > max on axis 2");
  disc_test::require_disc_error([&] { tree.refit(policy, disc::to_buffer(policy, bad)); },
                                "disc::lbvh::refit: box 5 has min > max");
  disc_test::require_disc_error(
      [&] { tree.refit(policy, disc::to_buffer(policy, std::vector<disc::aabb<float>>(3))); },
      "disc::lbvh::refit: boxes has 3 elements");
  bad = boxes;
  bad[99].max.x = std::numeric_limits<float>::infinity();
  disc_test::require_disc_error(
      [&] { (void)tree.query_overlaps(policy, disc::to_buffer(policy, bad)); },
      "disc::lbvh::query_overlaps: query box 99 has a coordinate that is NaN or infinite");
  disc_test::require_disc_error(
      [&] { (void)tree.query_overlaps(policy, disc::to_buffer(policy, boxes), -1.0f); },
      "disc::lbvh::query_overlaps: margin must be finite and >= 0");
  disc_test::require_disc_error([&] { (void)tree.self_overlaps(policy, nan); },
                                "disc::lbvh::self_overlaps: margin");
  auto points = random_points<float>(20, 1, 0, 1);
  disc_test::require_disc_error(
      [&] { (void)tree.query_nearest(policy, disc::to_buffer(policy, points), 0); },
      "disc::lbvh::query_nearest: k must be at least 1");
  points[12].z = nan;
  disc_test::require_disc_error(
      [&] { (void)tree.query_nearest(policy, disc::to_buffer(policy, points), 3); },
      "disc::lbvh::query_nearest: query point 12");
  // The tree still answers after the failed calls.
  REQUIRE(disc::to_host(policy, tree.self_overlaps(policy, 0.0f)) == sweep_pairs(boxes, 0.0f));
}

#if DISC_HAS_CUDA
TEST_CASE("lbvh gives identical results on host and cuda", "[spatial][cuda]") {
  disc::host h;
  disc::cuda d;
  const auto boxes = make_scene<float>(scene::clustered, 20'000, 31);
  const auto queries = make_scene<float>(scene::clustered, 2'000, 32);
  const auto points = random_points<float>(2'000, 33, 0, 100);
  disc::lbvh<float, disc::host_memory> th(h, boxes);
  disc::lbvh<float, disc::device_memory> td(d, disc::to_buffer(d, boxes));
  auto rh = th.query_overlaps(h, queries, 0.3f);
  auto rd = td.query_overlaps(d, disc::to_buffer(d, queries), 0.3f);
  REQUIRE(disc::to_host(h, rh.offsets) == disc::to_host(d, rd.offsets));
  REQUIRE(disc::to_host(h, rh.indices) == disc::to_host(d, rd.indices));
  REQUIRE(disc::to_host(h, th.self_overlaps(h, 0.1f))
          == disc::to_host(d, td.self_overlaps(d, 0.1f)));
  auto nh = th.query_nearest(h, points, 7);
  auto nd = td.query_nearest(d, disc::to_buffer(d, points), 7);
  REQUIRE(disc::to_host(h, nh.indices) == disc::to_host(d, nd.indices));
  REQUIRE(disc::to_host(h, nh.distances) == disc::to_host(d, nd.distances));  // bitwise
  const auto bh = th.bounds(), bd = td.bounds();
  REQUIRE((bh.min.x == bd.min.x && bh.max.z == bd.max.z));
}
#endif

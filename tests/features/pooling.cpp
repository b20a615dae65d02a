// Distinctiveness, exact coverage, mask pooling and view quality against direct double-precision
// references on seeded grids, for every policy (host and, in the nvcc binary, CUDA).
#include "../support/test_support.hpp"

#include <disc/features.hpp>

#include <cmath>
#include <random>
#include <vector>

namespace features_pooling_test {

using disc_test::make_policy;

struct frame {
  std::uint32_t gr, gc, c, h, w;
  std::vector<float> f, global;
};

inline frame random_frame(std::uint32_t gr, std::uint32_t gc, std::uint32_t c, std::uint32_t h,
                          std::uint32_t w, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> dist(0.0f, 1.0f);
  frame fr{gr, gc, c, h, w, std::vector<float>(std::size_t{gr} * gc * c), std::vector<float>(c)};
  for (auto& x : fr.f)
    x = dist(rng);
  for (auto& x : fr.global)
    x = dist(rng) + 0.5f;  // biased so that some masks score S_sem > 0
  return fr;
}

template <class B>
disc::patch_grid<float> grid_of(const frame& fr, const B& f, const B& g) {
  return {f.view(), g.view(), fr.gr, fr.gc, fr.c, fr.h, fr.w};
}

inline std::vector<double> reference_d(const frame& fr, double eps) {
  const std::size_t p = std::size_t{fr.gr} * fr.gc;
  std::vector<double> mean(fr.c, 0.0), d(p);
  for (std::size_t q = 0; q < p; ++q)
    for (std::size_t c = 0; c < fr.c; ++c)
      mean[c] += fr.f[q * fr.c + c] / double(p);
  double total = 0;
  for (std::size_t q = 0; q < p; ++q) {
    double sq = 0;
    for (std::size_t c = 0; c < fr.c; ++c)
      sq += std::pow(fr.f[q * fr.c + c] - mean[c], 2);
    d[q] = std::sqrt(sq);
    total += d[q];
  }
  for (auto& x : d)
    x /= total / double(p) + eps;
  return d;
}

// Direct reference: walk every pixel, for every mask, with floating-point patch bounds.
inline std::vector<double> reference_counts(const frame& fr, const std::vector<std::int32_t>& lab,
                                            std::uint32_t n) {
  std::vector<double> counts(std::size_t{n} * fr.gr * fr.gc, 0.0);
  for (std::uint32_t y = 0; y < fr.h; ++y)
    for (std::uint32_t x = 0; x < fr.w; ++x) {
      const auto l = lab[std::size_t{y} * fr.w + x];
      if (l == 0) continue;
      std::uint32_t i = 0, j = 0;
      while (std::floor(double(i + 1) * fr.h / fr.gr) <= y)
        ++i;
      while (std::floor(double(j + 1) * fr.w / fr.gc) <= x)
        ++j;
      counts[(std::size_t(l) - 1) * fr.gr * fr.gc + i * fr.gc + j] += 1;
    }
  return counts;
}

inline double patch_pixels(const frame& fr, std::size_t q) {
  const std::size_t i = q / fr.gc, j = q % fr.gc;
  auto rb = [&](std::size_t a) {
    return std::floor(double(a) * fr.h / fr.gr);
  };
  auto cb = [&](std::size_t a) {
    return std::floor(double(a) * fr.w / fr.gc);
  };
  return (rb(i + 1) - rb(i)) * (cb(j + 1) - cb(j));
}

// Random blobs (rectangles) as a label image; label n+1 never appears so mask n is empty.
inline std::vector<std::int32_t> random_labels(const frame& fr, std::uint32_t n,
                                               std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<std::int32_t> lab(std::size_t{fr.h} * fr.w, 0);
  for (std::uint32_t k = 1; k < n; ++k) {
    std::uniform_int_distribution<std::uint32_t> ys(0, fr.h - 1), xs(0, fr.w - 1);
    auto y0 = ys(rng), y1 = ys(rng), x0 = xs(rng), x1 = xs(rng);
    for (auto y = std::min(y0, y1); y <= std::max(y0, y1); ++y)
      for (auto x = std::min(x0, x1); x <= std::max(x0, x1); ++x)
        lab[std::size_t{y} * fr.w + x] = static_cast<std::int32_t>(k);
  }
  return lab;
}

}  // namespace features_pooling_test

using namespace features_pooling_test;

TEMPLATE_TEST_CASE("distinctiveness matches a double-precision reference", "[features]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  for (auto [gr, gc, c] : {std::array<std::uint32_t, 3>{1, 1, 1}, {7, 5, 3}, {37, 37, 64}}) {
    auto fr = random_frame(gr, gc, c, 100, 80, gr * 31 + c);
    auto f = disc::to_buffer(policy, fr.f);
    auto g = disc::to_buffer(policy, fr.global);
    disc::buffer<float, disc::memory_space_t<TestType>> d(policy, std::size_t{gr} * gc);
    disc::distinctiveness(policy, grid_of(fr, f, g), d);
    auto got = disc::to_host(policy, d);
    auto want = reference_d(fr, 1e-6);
    for (std::size_t q = 0; q < got.size(); ++q)
      REQUIRE(got[q] == Approx(want[q]).margin(1e-4));
  }
}

TEMPLATE_TEST_CASE("coverage is exact for aligned, straddling, one-pixel and full masks",
                   "[features]", DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  // 10 x 14 image over a 3 x 4 grid: patch rows [0,3) [3,6) [6,10), columns [0,3) [3,7) [7,10)
  // [10,14) -- uneven on purpose.
  frame fr{3, 4, 1, 10, 14, {}, {}};
  std::vector<std::int32_t> lab(140, 0);
  auto set = [&](std::int32_t k, std::uint32_t y0, std::uint32_t y1, std::uint32_t x0,
                 std::uint32_t x1) {
    for (auto y = y0; y < y1; ++y)
      for (auto x = x0; x < x1; ++x)
        lab[y * 14 + x] = k;
  };
  set(1, 3, 6, 3, 7);     // exactly patch (1, 1)
  set(2, 0, 2, 5, 9);     // straddles patches (0, 1) and (0, 2)
  set(3, 9, 10, 13, 14);  // one pixel, the last one
  std::vector<std::uint8_t> all(4 * 140, 0);
  std::fill(all.begin() + 3 * 140, all.end(), std::uint8_t{1});  // binary mask 3: everything
  auto labels = disc::to_buffer(policy, lab);
  auto binary = disc::to_buffer(policy, all);
  disc::mask_set masks{labels.view(), binary.view(), 4, 10, 14};
  disc::patch_layout layout{3, 4, 10, 14};
  auto cov = disc::compute_coverage(policy, layout, masks);
  auto off = disc::to_host(policy, cov.offsets);
  auto patch = disc::to_host(policy, cov.patch);
  auto frac = disc::to_host(policy, cov.coverage);
  auto pix = disc::to_host(policy, cov.pixels);
  // Mask 3 loses only patch 5 entirely to the labels: 11 of the 12 patches remain.
  REQUIRE(off == std::vector<std::uint32_t>{0, 1, 3, 4, 15});
  REQUIRE(patch[0] == 5);
  REQUIRE(frac[0] == 1.0f);
  REQUIRE(patch[1] == 1);
  REQUIRE(pix[1] == 4);  // rows 0-1, columns 5-6
  REQUIRE(frac[1] == Approx(4.0 / 12.0));
  REQUIRE(patch[2] == 2);
  REQUIRE(frac[2] == Approx(4.0 / 9.0));
  REQUIRE(patch[3] == 11);
  REQUIRE(pix[3] == 1);
  REQUIRE(frac[3] == Approx(1.0 / 16.0));
  // Mask 3 (binary, everything) loses the labelled pixels to the label image (priority).
  std::uint32_t total = 0;
  for (std::size_t e = off[3]; e < off[4]; ++e)
    total += pix[e];
  REQUIRE(total == 140 - 12 - 8 - 1);
}

TEMPLATE_TEST_CASE("mask pooling and view quality match a direct reference", "[features]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  auto fr = random_frame(9, 11, 16, 61, 83, 7);
  const std::uint32_t n = 6;
  auto lab = random_labels(fr, n, 11);
  auto f = disc::to_buffer(policy, fr.f);
  auto g = disc::to_buffer(policy, fr.global);
  auto grid = grid_of(fr, f, g);
  disc::buffer<float, disc::memory_space_t<TestType>> d(policy, grid.patch_count());
  disc::distinctiveness(policy, grid, d);
  auto labels = disc::to_buffer(policy, lab);
  auto pooled = disc::pool_masks(policy, grid, disc::mask_set{labels.view(), {}, n, 61, 83},
                                 disc::view<const float>(d.view()));
  auto plain = disc::pool_masks(policy, grid, disc::mask_set{labels.view(), {}, n, 61, 83});
  auto q = disc::to_host(policy, disc::view_quality(policy, grid, pooled));

  auto dref = reference_d(fr, 1e-6);
  auto counts = reference_counts(fr, lab, n);
  auto feat = disc::to_host(policy, pooled.features);
  auto pfeat = disc::to_host(policy, plain.features);
  auto status = disc::to_host(policy, pooled.status);
  auto pixels = disc::to_host(policy, pooled.pixels);
  const std::size_t p = grid.patch_count();
  for (std::uint32_t k = 0; k < n; ++k) {
    CAPTURE(k);
    double area = 0, dsum = 0, wsum = 0;
    std::vector<double> acc(fr.c, 0.0), pacc(fr.c, 0.0);
    for (std::size_t s = 0; s < p; ++s) {
      const double cnt = counts[k * p + s], cov = cnt / patch_pixels(fr, s);
      area += cnt;
      dsum += cnt * dref[s];
      wsum += cov * dref[s];
      for (std::size_t c = 0; c < fr.c; ++c) {
        acc[c] += cov * dref[s] * fr.f[s * fr.c + c];
        pacc[c] += cov * fr.f[s * fr.c + c];
      }
    }
    REQUIRE(pixels[k] == area);
    if (area == 0) {
      REQUIRE(status[k] == disc::pool_status::no_pixels);
      REQUIRE(q[k].quality == 0.0f);
      continue;
    }
    REQUIRE(status[k] == disc::pool_status::ok);
    double norm = 0, pnorm = 0, dot = 0, gnorm = 0;
    for (std::size_t c = 0; c < fr.c; ++c) {
      norm += acc[c] * acc[c];
      pnorm += pacc[c] * pacc[c];
    }
    for (std::size_t c = 0; c < fr.c; ++c) {
      REQUIRE(feat[k * fr.c + c] == Approx(acc[c] / std::sqrt(norm)).margin(2e-5));
      REQUIRE(pfeat[k * fr.c + c] == Approx(pacc[c] / std::sqrt(pnorm)).margin(2e-5));
      dot += acc[c] / std::sqrt(norm) * fr.global[c];
      gnorm += double(fr.global[c]) * fr.global[c];
    }
    const double s_size = std::min(3.3 * area / (61.0 * 83.0), 1.0);
    const double s_sem = std::clamp(dot / std::sqrt(gnorm), 0.0, 1.0);
    const double s_dist = 0.5 + 0.5 * dsum / area;
    REQUIRE(q[k].size == Approx(s_size).margin(1e-6));
    REQUIRE(q[k].angle == 1.0f);
    REQUIRE(q[k].sem == Approx(s_sem).margin(1e-5));
    REQUIRE(q[k].dist == Approx(s_dist).margin(1e-5));
    REQUIRE(q[k].quality == Approx(s_size * s_sem * s_dist).margin(1e-5));
  }
}

TEMPLATE_TEST_CASE("the unchecked stages give what the checked ones give", "[features]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  auto fr = random_frame(9, 11, 16, 61, 83, 8);
  const std::uint32_t n = 7;
  auto labels = disc::to_buffer(policy, random_labels(fr, n, 12));
  auto f = disc::to_buffer(policy, fr.f);
  auto g = disc::to_buffer(policy, fr.global);
  auto grid = grid_of(fr, f, g);
  const disc::mask_set ms{labels.view(), {}, n, 61, 83};
  disc::buffer<float, disc::memory_space_t<TestType>> d(policy, grid.patch_count()),
      du(policy, grid.patch_count());
  disc::distinctiveness(policy, grid, d);
  disc::distinctiveness(policy, disc::unchecked, grid, du);
  CHECK(disc::to_host(policy, d) == disc::to_host(policy, du));
  const auto cov = disc::compute_coverage(policy, grid.layout(), ms);
  const auto covu = disc::compute_coverage(policy, disc::unchecked, grid.layout(), ms);
  CHECK(cov.entries == covu.entries);
  CHECK(disc::to_host(policy, cov.coverage) == disc::to_host(policy, covu.coverage));
  const auto pooled = disc::pool_masks(policy, grid, cov, disc::view<const float>(d.view()));
  const auto pooledu =
      disc::pool_masks(policy, disc::unchecked, grid, covu, disc::view<const float>(du.view()));
  CHECK(disc::to_host(policy, pooled.features) == disc::to_host(policy, pooledu.features));
  const auto plain = disc::pool_masks(policy, grid, ms);
  const auto plainu = disc::pool_masks(policy, disc::unchecked, grid, ms);
  CHECK(disc::to_host(policy, plain.features) == disc::to_host(policy, plainu.features));
  const auto q = disc::to_host(policy, disc::view_quality(policy, grid, pooled));
  const auto qu = disc::to_host(policy, disc::view_quality(policy, disc::unchecked, grid, pooledu));
  REQUIRE(q.size() == qu.size());
  for (std::size_t k = 0; k < q.size(); ++k)
    CHECK(q[k].quality == qu[k].quality);
  // Shapes are still checked without the scans.
  const disc::mask_set small{labels.view(), {}, n, 60, 83};
  disc_test::require_disc_error(
      [&] { disc::compute_coverage(policy, disc::unchecked, grid.layout(), small); },
      "disc::mask_coverage: masks are 60 x 83");
  auto short_grid = grid;
  short_grid.channels = 15;
  disc_test::require_disc_error(
      [&] { disc::distinctiveness(policy, disc::unchecked, short_grid, du); },
      "disc::distinctiveness: features has");
}

TEMPLATE_TEST_CASE("S_angle is the mean facing term over each segment's voxels", "[features]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  auto fr = random_frame(2, 2, 4, 4, 4, 3);
  std::vector<std::int32_t> lab(16, 1);
  lab[0] = 2;
  auto f = disc::to_buffer(policy, fr.f);
  auto g = disc::to_buffer(policy, fr.global);
  auto labels = disc::to_buffer(policy, lab);
  auto grid = grid_of(fr, f, g);
  auto pooled = disc::pool_masks(policy, grid, disc::mask_set{labels.view(), {}, 2, 4, 4});
  // Segment 0: a voxel facing the camera (1) and one seen edge-on from behind (0); segment 1:
  // one voxel at 60 degrees (0.5) scaled to non-unit lengths.
  std::vector<std::uint32_t> off{0, 2, 3};
  std::vector<float> rays{0, 0, 1, 0, 0, 1, 0, 0, 2};
  std::vector<float> normals{0, 0, -1, 0, 0, 1, 0, std::sqrt(3.0f) * 3, -3};
  auto ob = disc::to_buffer(policy, off);
  auto rb = disc::to_buffer(policy, rays);
  auto nb = disc::to_buffer(policy, normals);
  disc::view_quality_config cfg;
  cfg.size_lambda = 1.0f;
  auto q = disc::to_host(
      policy, disc::view_quality(policy, grid, pooled, {ob.view(), rb.view(), nb.view()}, cfg));
  REQUIRE(q[0].angle == Approx(0.5));
  REQUIRE(q[1].angle == Approx(0.5));
  REQUIRE(q[0].size == Approx(15.0 / 16.0));
  REQUIRE(q[0].geo == Approx(q[0].size * q[0].angle));
}

TEMPLATE_TEST_CASE("half grids pool like float grids within half precision", "[features]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  auto fr = random_frame(8, 8, 32, 64, 64, 5);
  std::vector<disc::half> fh(fr.f.size()), gh(fr.global.size());
  for (std::size_t i = 0; i < fh.size(); ++i)
    fh[i] = disc::from_float<disc::half>(fr.f[i]);
  for (std::size_t i = 0; i < gh.size(); ++i)
    gh[i] = disc::from_float<disc::half>(fr.global[i]);
  auto lab = random_labels(fr, 4, 9);
  auto labels = disc::to_buffer(policy, lab);
  auto f = disc::to_buffer(policy, fr.f);
  auto g = disc::to_buffer(policy, fr.global);
  auto f16 = disc::to_buffer(policy, fh);
  auto g16 = disc::to_buffer(policy, gh);
  disc::patch_grid<disc::half> grid16{f16.view(), g16.view(), 8, 8, 32, 64, 64};
  disc::mask_set masks{labels.view(), {}, 4, 64, 64};
  auto a = disc::to_host(policy, disc::pool_masks(policy, grid_of(fr, f, g), masks).features);
  auto b = disc::to_host(policy, disc::pool_masks(policy, grid16, masks).features);
  for (std::size_t i = 0; i < a.size(); ++i)
    REQUIRE(a[i] == Approx(b[i]).margin(2e-3));
}

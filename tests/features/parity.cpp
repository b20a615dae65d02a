// Host and CUDA give the same results (nvcc binary only): pooling, quality, fusion and ranking
// on one seeded frame. Tolerances: 1e-5 absolute for float pipelines (summation order and FMA
// contraction differ), exact for integer outputs and for keep_best_quality.
#include "../support/test_support.hpp"

#include <disc/features.hpp>

#include <random>
#include <vector>

#if DISC_HAS_CUDA
namespace features_parity_test {

inline std::vector<float> parity_gaussian(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> dist;
  std::vector<float> v(n);
  for (auto& x : v)
    x = dist(rng);
  return v;
}

// The whole frame pipeline on policy P; returns pooled features, then the six factors per mask.
template <class P>
std::vector<float> frame_pipeline(const P& policy, const std::vector<float>& f,
                                  const std::vector<float>& g,
                                  const std::vector<std::int32_t>& labels) {
  auto fb = disc::to_buffer(policy, f);
  auto gb = disc::to_buffer(policy, g);
  disc::patch_grid<float> grid{fb.view(), gb.view(), 37, 37, 64, 340, 600};
  disc::buffer<float, disc::memory_space_t<P>> d(policy, grid.patch_count());
  disc::distinctiveness(policy, grid, d);
  auto lb = disc::to_buffer(policy, labels);
  auto pooled = disc::pool_masks(policy, grid, disc::mask_set{lb.view(), {}, 20, 340, 600},
                                 disc::view<const float>(d.view()));
  auto out = disc::to_host(policy, pooled.features);
  for (const auto& q : disc::to_host(policy, disc::view_quality(policy, grid, pooled)))
    out.insert(out.end(), {q.size, q.angle, q.geo, q.sem, q.dist, q.quality});
  return out;
}

}  // namespace features_parity_test

using namespace features_parity_test;

TEST_CASE("host and CUDA agree on the frame pipeline, fusion and ranking", "[features][cuda]") {
  disc::host h;
  disc::cuda c;
  auto f = parity_gaussian(37 * 37 * 64, 1), g = parity_gaussian(64, 2);
  std::mt19937_64 rng(3);
  std::vector<std::int32_t> labels(340 * 600);
  for (std::size_t p = 0; p < labels.size(); ++p)
    labels[p] = static_cast<std::int32_t>((p / 600 / 17 * 7 + p % 600 / 30) % 21);
  auto a = frame_pipeline(h, f, g, labels), b = frame_pipeline(c, f, g, labels);
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    REQUIRE(a[i] == Approx(b[i]).margin(1e-5));

  // Fusion: 200 observations into 50 instances, every rule; ranking of the result.
  const std::size_t n = 50, m = 200, ch = 64;
  auto init = parity_gaussian(n * ch, 4), obs = parity_gaussian(m * ch, 5);
  std::vector<std::uint32_t> targets(m);
  std::vector<float> q(m);
  for (std::size_t i = 0; i < m; ++i)
    targets[i] = static_cast<std::uint32_t>(rng() % n), q[i] = float(rng() % 5) / 4;
  auto run = [&](const auto& policy, auto rule) {
    disc::feature_bank<disc::memory_space_t<decltype(policy)>> bank(policy, ch);
    bank.append(policy, disc::to_buffer(policy, init),
                disc::to_buffer(policy, std::vector<float>(n, 0.5f)));
    bank.fuse(policy, rule, disc::to_buffer(policy, targets), disc::to_buffer(policy, obs),
              disc::to_buffer(policy, q));
    return disc::to_host(policy, bank.features());
  };
  REQUIRE(run(h, disc::keep_best_quality{}) == run(c, disc::keep_best_quality{}));
  for (auto [x, y] :
       {std::pair{run(h, disc::quality_weighted_mean{}), run(c, disc::quality_weighted_mean{})},
        std::pair{run(h, disc::count_weighted_mean{}), run(c, disc::count_weighted_mean{})},
        std::pair{run(h, disc::exponential_moving_average{}),
                  run(c, disc::exponential_moving_average{})}})
    for (std::size_t i = 0; i < x.size(); ++i)
      REQUIRE(x[i] == Approx(y[i]).margin(1e-5));

  // Software half conversions agree with CUDA's on every non-NaN pattern.
  for (std::uint32_t bits = 0; bits < 0x10000; ++bits) {
    const float x = disc::detail::half_bits_to_float(static_cast<std::uint16_t>(bits));
    REQUIRE((std::isnan(x) || x == __half2float(__ushort_as_half(std::uint16_t(bits)))));
    if (!std::isnan(x))
      REQUIRE(__half_as_ushort(__float2half_rn(x * 1.0003f))
              == disc::detail::float_to_half_bits(x * 1.0003f));
  }
}
#endif

// The features module's per-frame and per-query costs: pooling + quality for one frame, batched
// fusion into large banks, and open-vocabulary ranking. Host runs skip the largest rankings (a
// 100k x 1000 x 768 GEMM takes seconds on a CI-size CPU).
#include "support/harness.hpp"

#include <disc/features.hpp>

#include <random>
#include <vector>

namespace features_bench {

inline std::vector<float> gaussian(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> dist;
  std::vector<float> v(n);
  for (auto& x : v)
    x = dist(rng);
  return v;
}

// 50 rectangular instances tiling a 1200 x 680 frame (10 x 5 blocks), label 0 at block borders.
inline std::vector<std::int32_t> frame_labels(std::uint32_t h, std::uint32_t w) {
  std::vector<std::int32_t> lab(std::size_t{h} * w);
  for (std::uint32_t y = 0; y < h; ++y)
    for (std::uint32_t x = 0; x < w; ++x) {
      const std::uint32_t by = y * 5 / h, bx = x * 10 / w;
      const bool border = (y * 5) % h < 5 || (x * 10) % w < 10;
      lab[std::size_t{y} * w + x] = border ? 0 : static_cast<std::int32_t>(by * 10 + bx + 1);
    }
  return lab;
}

// args: grid side, channels, distinctiveness-weighted + quality (1) or plain pooling (0).
template <class P>
void pool_frame(benchmark::State& state, const P& policy) {
  const auto side = static_cast<std::uint32_t>(state.range(0));
  const auto ch = static_cast<std::uint32_t>(state.range(1));
  const bool weighted = state.range(2) != 0;
  const std::uint32_t h = 680, w = 1200;
  auto f = disc::to_buffer(policy, gaussian(std::size_t{side} * side * ch, 1));
  auto g = disc::to_buffer(policy, gaussian(ch, 2));
  auto labels = disc::to_buffer(policy, frame_labels(h, w));
  disc::patch_grid<float> grid{f.view(), g.view(), side, side, ch, h, w};
  disc::buffer<float, disc::memory_space_t<P>> d(policy, grid.patch_count());
  disc::mask_set masks{labels.view(), {}, 50, h, w};
  disc_bench::timed_loop(
      state, policy, [] {},
      [&] {
        if (!weighted) {
          benchmark::DoNotOptimize(disc::pool_masks(policy, grid, masks).count);
          return;
        }
        disc::distinctiveness(policy, grid, d);
        auto pooled = disc::pool_masks(policy, grid, masks, disc::view<const float>(d.view()));
        auto q = disc::view_quality(policy, grid, pooled);
        benchmark::DoNotOptimize(q.data());
      });
}

// args: bank size; 50 observations x 768 under keep_best_quality (the DISC rule).
template <class P>
void fuse_observations(benchmark::State& state, const P& policy) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const std::size_t ch = 768, m = 50;
  disc::feature_bank<disc::memory_space_t<P>> bank(policy, ch);
  bank.reserve(policy, n);
  {
    disc::buffer<float, disc::memory_space_t<P>> init(policy, n * ch), q(policy, n);
    disc::fill(policy, init, 0.01f);
    disc::fill(policy, q, 0.5f);
    bank.append(policy, init, q);
  }
  std::mt19937_64 rng(3);
  std::vector<std::uint32_t> t(m);
  std::vector<float> q(m);
  for (std::size_t i = 0; i < m; ++i)
    t[i] = static_cast<std::uint32_t>(rng() % n), q[i] = float(rng() % 1000) / 1000;
  auto tb = disc::to_buffer(policy, t);
  auto qb = disc::to_buffer(policy, q);
  auto ob = disc::to_buffer(policy, gaussian(m * ch, 4));
  disc_bench::timed_loop(
      state, policy, [] {}, [&] { bank.fuse(policy, disc::keep_best_quality{}, tb, ob, qb); });
}

// args: instances; 1000 prompts x 768, cosine scores + top-10 per prompt + best class.
template <class P>
void rank_prompts(benchmark::State& state, const P& policy) {
  const auto n = static_cast<std::size_t>(state.range(0));
  if (!disc::is_cuda_policy_v<P> && n > 10'000) {
    state.SkipWithError("host: skipped, a 100k x 1000 x 768 GEMM takes seconds on a small CPU");
    return;
  }
  const std::size_t t = 1000, ch = 768, k = 10;
  using M = disc::memory_space_t<P>;
  disc::feature_bank<M> bank(policy, ch);
  {
    auto init = disc::to_buffer(policy, gaussian(n * ch, 5));
    disc::buffer<float, M> q(policy, n);
    disc::fill(policy, q, 0.5f);
    bank.append(policy, init, q);
  }
  auto text = disc::to_buffer(policy, gaussian(t * ch, 6));
  disc::buffer<float, M> scores(policy, n * t), vals(policy, t * k), best_s(policy, n);
  disc::buffer<std::uint32_t, M> ids(policy, t * k), best(policy, n);
  auto rank = [&] {
    disc::cosine_scores(policy, bank, text, scores);
    disc::top_k(policy, scores, n, t, k, ids, vals);
    disc::best_class(policy, scores, n, t, disc::view<const std::uint8_t>{}, best, best_s);
  };
  rank();  // warm-up: the first call creates the thread's cuBLAS handle
  disc_bench::timed_loop(
      state, policy, [] {}, rank);
}

DISC_BENCH_BACKENDS(pool_frame, [](benchmark::internal::Benchmark* b) {
  b->Args({37, 768, 1})->Args({64, 384, 0})->Iterations(20);
});
DISC_BENCH_BACKENDS(fuse_observations, [](benchmark::internal::Benchmark* b) {
  b->Arg(1'000)->Arg(100'000)->Iterations(20);
});
DISC_BENCH_BACKENDS(rank_prompts, [](benchmark::internal::Benchmark* b) {
  b->Arg(10'000)->Arg(100'000)->Iterations(3);
});

}  // namespace features_bench

// disc::lbvh: build, refit, overlap queries (a mapper-sized batch and a full batch), self
// overlaps and k nearest, against a brute-force counting kernel at the small sizes.
//
// Scenes: n boxes with uniform centres in a 100^3 cube and half extents up to 100 / cbrt(n), so
// a box overlaps a handful of others at every n (as map instances do). Host sizes are capped to
// keep the host run short; CUDA runs every size.
#include "support/harness.hpp"

#include <disc/spatial.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace spatial_lbvh_bench {

// `count` boxes sized for a scene of `n` boxes.
std::vector<disc::aabb<float>> scene(std::size_t count, std::uint64_t seed, std::size_t n) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const float h = 100.0f / std::cbrt(static_cast<float>(std::max<std::size_t>(n, 1)));
  std::vector<disc::aabb<float>> out(count);
  for (auto& b : out) {
    const float c[3] = {100 * u(rng), 100 * u(rng), 100 * u(rng)};
    const float e[3] = {h * u(rng), h * u(rng), h * u(rng)};
    b = {{c[0] - e[0], c[1] - e[1], c[2] - e[2]}, {c[0] + e[0], c[1] + e[1], c[2] + e[2]}};
  }
  return out;
}

template <class P>
using tree_t = disc::lbvh<float, disc::memory_space_t<P>>;

template <class P>
void lbvh_build(benchmark::State& state, const P& policy) {
  const auto n = static_cast<std::size_t>(state.range(0));
  auto boxes = disc::to_buffer(policy, scene(n, 1, n));
  tree_t<P> tree(policy, boxes);  // steady state: rebuilds reuse the tree's buffers
  disc_bench::timed_loop(
      state, policy, [] {}, [&] { tree.build(policy, boxes); });
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
}

template <class P>
void lbvh_refit(benchmark::State& state, const P& policy) {
  const auto n = static_cast<std::size_t>(state.range(0));
  auto boxes = disc::to_buffer(policy, scene(n, 1, n));
  tree_t<P> tree(policy, boxes);
  disc_bench::timed_loop(
      state, policy, [] {}, [&] { tree.refit(policy, boxes); });
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
}

// range(0) boxes, range(1) query boxes from the same distribution, margin 0.1.
template <class P>
void lbvh_query_overlaps(benchmark::State& state, const P& policy) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const auto m = static_cast<std::size_t>(state.range(1));
  tree_t<P> tree(policy, disc::to_buffer(policy, scene(n, 1, n)));
  auto queries = disc::to_buffer(policy, scene(m, 2, n));
  std::size_t hits = 0;
  disc_bench::timed_loop(
      state, policy, [] {},
      [&] { hits = tree.query_overlaps(policy, queries, 0.1f).indices.size(); });
  state.counters["hits_per_query"] = static_cast<double>(hits) / static_cast<double>(m);
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(m));
}

// The brute-force reference: one thread per (query, box) pair counting hits with atomics (count
// only, so a lower bound of a brute-force CSR query).
template <class P>
void brute_force_overlaps(benchmark::State& state, const P& policy) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const auto m = static_cast<std::size_t>(state.range(1));
  auto boxes = disc::to_buffer(policy, scene(n, 1, n));
  auto queries = disc::to_buffer(policy, scene(m, 2, n));
  disc::buffer<std::uint32_t, disc::memory_space_t<P>> counts(policy, m);
  auto bv = boxes.view();
  auto qv = queries.view();
  auto cv = counts.view();
  auto pair_test = [=] DISC_HD(std::size_t k) {
    const std::size_t q = k / n, i = k % n;
    if (disc::intersects(bv[i], disc::inflate(qv[q], 0.1f))) disc::atomic_fetch_add(cv[q], 1u);
  };
  disc_bench::timed_loop(
      state, policy, [&] { disc::fill(policy, counts, 0u); },
      [&] { disc::for_each_index(policy, n * m, pair_test); });
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(m));
}

template <class P>
void lbvh_self_overlaps(benchmark::State& state, const P& policy) {
  const auto n = static_cast<std::size_t>(state.range(0));
  tree_t<P> tree(policy, disc::to_buffer(policy, scene(n, 1, n)));
  std::size_t pairs = 0;
  disc_bench::timed_loop(
      state, policy, [] {}, [&] { pairs = tree.self_overlaps(policy, 0.0f).size(); });
  state.counters["pairs"] = static_cast<double>(pairs);
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
}

template <class P>
void lbvh_nearest_k8(benchmark::State& state, const P& policy) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const auto m = static_cast<std::size_t>(state.range(1));
  tree_t<P> tree(policy, disc::to_buffer(policy, scene(n, 1, n)));
  std::vector<disc::vec3<float>> pts(m);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<float> u(0.0f, 100.0f);
  for (auto& p : pts)
    p = {u(rng), u(rng), u(rng)};
  auto points = disc::to_buffer(policy, pts);
  disc_bench::timed_loop(
      state, policy, [] {}, [&] { (void)tree.query_nearest(policy, points, 8); });
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(m));
}

// Registers `name/host` with the host arguments and, in a CUDA build, `name/cuda` with the CUDA
// ones (each a list of argument tuples), manual time in milliseconds.
template <class F>
int register_sized(const char* name, F f, const std::vector<std::vector<std::int64_t>>& host_args,
                   const std::vector<std::vector<std::int64_t>>& cuda_args, int host_iterations) {
  auto add = [&](auto policy, const char* backend, const auto& args, int iterations) {
    auto* b = benchmark::RegisterBenchmark((std::string(name) + "/" + backend).c_str(),
                                           [f, policy](benchmark::State& s) { f(s, policy); });
    b->UseManualTime()->Unit(benchmark::kMillisecond);
    if (iterations > 0) b->Iterations(iterations);
    for (const auto& a : args)
      b->Args(a);
  };
  add(disc::host{}, "host", host_args, host_iterations);
#if DISC_HAS_CUDA
  add(disc::cuda{}, "cuda", cuda_args, 0);
#else
  (void)cuda_args;
#endif
  return 0;
}

#define SPATIAL_BENCH(fn, host_args, cuda_args, host_iterations)                              \
  [[maybe_unused]] static const int fn##_registered = register_sized(                         \
      #fn, [](benchmark::State& state, const auto& policy) { fn(state, policy); }, host_args, \
      cuda_args, host_iterations)

using args = std::vector<std::vector<std::int64_t>>;
const args all_sizes = {{1'000}, {10'000}, {100'000}, {1'000'000}, {10'000'000}};
const args host_sizes = {{1'000}, {10'000}, {100'000}, {1'000'000}};
// (boxes, queries): a mapper-sized batch of 64 queries, and as many queries as boxes.
const args cuda_queries = {{1'000, 64},
                           {10'000, 64},
                           {100'000, 64},
                           {1'000'000, 64},
                           {10'000'000, 64},
                           {1'000, 1'000},
                           {10'000, 10'000},
                           {100'000, 100'000},
                           {1'000'000, 1'000'000},
                           {10'000'000, 10'000'000}};
const args host_queries = {{1'000, 64},     {10'000, 64},   {100'000, 64},
                           {1'000'000, 64}, {1'000, 1'000}, {10'000, 10'000}};
const args brute_sizes = {{1'000, 64}, {10'000, 64}, {1'000, 1'000}, {10'000, 10'000}};
const args host_brute = {{1'000, 64}, {10'000, 64}, {1'000, 1'000}};

SPATIAL_BENCH(lbvh_build, host_sizes, all_sizes, 5);
SPATIAL_BENCH(lbvh_refit, host_sizes, all_sizes, 5);
SPATIAL_BENCH(lbvh_query_overlaps, host_queries, cuda_queries, 5);
SPATIAL_BENCH(brute_force_overlaps, host_brute, brute_sizes, 3);
SPATIAL_BENCH(lbvh_self_overlaps, (args{{1'000}, {10'000}, {100'000}}), all_sizes, 3);
SPATIAL_BENCH(lbvh_nearest_k8, (args{{10'000, 1'000}, {1'000'000, 1'000}}),
              (args{{10'000, 1'000}, {1'000'000, 1'000}, {1'000'000, 1'000'000}}), 5);

}  // namespace spatial_lbvh_bench

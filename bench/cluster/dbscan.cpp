// disc::dbscan on synthetic depth-camera-like clouds: points sampled on the faces of random boxes
// in a 5 m room at a fixed surface density (1.25 points per cm^2, a few hundred points in the
// 3 x 3 x 3 cells around a point) at every size, as in a depth frame. eps 0.05, min points 10.
#include "support/harness.hpp"

#include <disc/cluster.hpp>

#include <random>
#include <vector>

namespace dbscan_bench {

/// `n` points on the faces of random boxes (edges 0.2 - 1.5 m) in [0, 5]^3, enough boxes for
/// 12,500 points per m^2, faces chosen by area, with 2 mm of noise; 2 % uniform clutter.
std::vector<disc::vec3f> box_room(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::normal_distribution<float> noise(0.0f, 0.002f);
  struct face {
    disc::vec3f lo, size;  // size is 0 along the face's normal
  };
  std::vector<face> faces;
  std::vector<double> areas;
  for (double area = 0; area < static_cast<double>(n) / 12500.0;) {
    disc::vec3f s{0.2f + 1.3f * u(rng), 0.2f + 1.3f * u(rng), 0.2f + 1.3f * u(rng)};
    disc::vec3f lo{(5.0f - s.x) * u(rng), (5.0f - s.y) * u(rng), (5.0f - s.z) * u(rng)};
    for (int f = 0; f < 6; ++f) {
      face q{lo, s};
      q.lo[f / 2] += (f % 2) * s[f / 2];
      q.size[f / 2] = 0;
      const double a = double(s.x) * s.y * s.z / s[f / 2];
      faces.push_back(q);
      areas.push_back(a);
      area += a;
    }
  }
  std::discrete_distribution<std::size_t> pick(areas.begin(), areas.end());
  std::vector<disc::vec3f> out(n);
  for (auto& p : out) {
    if (u(rng) < 0.02f) {
      p = {5.0f * u(rng), 5.0f * u(rng), 5.0f * u(rng)};
      continue;
    }
    const face& f = faces[pick(rng)];
    p = {f.lo.x + u(rng) * f.size.x + noise(rng), f.lo.y + u(rng) * f.size.y + noise(rng),
         f.lo.z + u(rng) * f.size.z + noise(rng)};
  }
  return out;
}

template <class P>
void dbscan(benchmark::State& state, const P& policy) {
  const auto n = static_cast<std::size_t>(state.range(0));
  auto points = disc::to_buffer(policy, box_room(n, 1));
  std::size_t clusters = 0;
  disc_bench::timed_loop(
      state, policy, [] {},
      [&] { clusters = disc::dbscan(policy, points, 0.05f, 10).total_clusters; });
  state.counters["clusters"] = static_cast<double>(clusters);
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
}

template <class P>
void configure(benchmark::internal::Benchmark* b, const P&) {
  b->Arg(100000)->Arg(1000000);
  if constexpr (disc::is_cuda_policy_v<P>) {
    b->Arg(10000000);
  } else {
    b->Iterations(3);  // keeps the host runs well under a minute
  }
}

DISC_BENCH_BACKENDS(dbscan, [](auto* b, const auto& policy) { configure(b, policy); });

}  // namespace dbscan_bench

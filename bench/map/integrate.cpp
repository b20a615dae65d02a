// disc::mapper::integrate per stage on a map that already holds N instances (0, 1 k, 10 k, 50 k):
// a 640x480 frame of a plane 2 m ahead cut into 50 masks (a 10 x 5 grid) with random 64-channel
// DINO and CLIP grids. The map is filled by the same frame seen from cameras 10 m apart (50 new
// instances each); the timed frames look again at the first place, so every segment associates
// with an existing instance. The time must stay flat as the map grows.
#include "support/harness.hpp"

#include <disc/map/mapper.hpp>

#include <random>
#include <string>
#include <vector>

namespace map_integrate_bench {

constexpr int W = 640, H = 480;
constexpr std::uint32_t C = 64, GR = 30, GC = 40;

template <class P>
struct frame {
  disc::buffer<float, disc::memory_space_t<P>> depth, dino, clip, global;
  disc::buffer<std::int32_t, disc::memory_space_t<P>> labels;

  frame(const P& policy, std::uint64_t seed) {
    std::vector<float> d(W * H, 2.0f);
    std::vector<std::int32_t> l(W * H);
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u)
        l[static_cast<std::size_t>(v * W + u)] = 1 + (u * 10 / W) + 10 * (v * 5 / H);
    std::mt19937_64 rng(seed);
    std::normal_distribution<float> g;
    std::vector<float> f(GR * GC * C), c(GR * GC * C), gl(C, 0.0f);
    for (auto& x : f)
      x = g(rng);
    for (std::size_t i = 0; i < c.size(); ++i) {
      c[i] = g(rng);
      gl[i % C] += c[i];
    }
    depth = disc::to_buffer(policy, d);
    labels = disc::to_buffer(policy, l);
    dino = disc::to_buffer(policy, f);
    clip = disc::to_buffer(policy, c);
    global = disc::to_buffer(policy, gl);
  }
  disc::frame_input<float> input(float x) const {
    disc::frame_input<float> in;
    in.camera = {500.0f, 500.0f, 319.5f, 239.5f, W, H};
    in.depth = disc::depth_view::metres(depth, W, H);
    in.camera_to_world(0, 3) = x;
    in.masks = disc::frame_masks::from_labels(labels, 50, W, H);
    in.dino = {dino, {}, GR, GC, C, H, W};
    in.clip = {clip, global, GR, GC, C, H, W};
    return in;
  }
};

template <class P>
void integrate(benchmark::State& state, const P& policy) {
  const auto instances = static_cast<std::size_t>(state.range(0));
  disc::mapper_config cfg;
  cfg.frontend.stride = 2;
  disc::mapper<P> m(policy, cfg, C, C);
  const frame<P> f(policy, 1);
  for (std::size_t k = 0; m.map().alive_count() < instances; ++k)
    m.integrate(f.input(10.0f * static_cast<float>(k + 1)));
  m.integrate(f.input(0.0f));
  disc::stage_times sum;
  std::size_t runs = 0, active = 0;
  disc_bench::timed_loop(
      state, policy, [] {},
      [&] {
        const auto st = m.integrate(f.input(0.0f));
        sum.frontend_ms += st.time.frontend_ms;
        sum.features_ms += st.time.features_ms;
        sum.broad_phase_ms += st.time.broad_phase_ms;
        sum.overlap_ms += st.time.overlap_ms;
        sum.update_ms += st.time.update_ms;
        active = st.active;
        ++runs;
      });
  const double n = static_cast<double>(runs ? runs : 1);
  state.counters["instances"] = static_cast<double>(m.map().alive_count());
  state.counters["active"] = static_cast<double>(active);
  state.counters["frontend_ms"] = sum.frontend_ms / n;
  state.counters["features_ms"] = sum.features_ms / n;
  state.counters["broad_ms"] = sum.broad_phase_ms / n;
  state.counters["overlap_ms"] = sum.overlap_ms / n;
  state.counters["update_ms"] = sum.update_ms / n;
}

DISC_BENCH_BACKENDS(integrate, [](benchmark::internal::Benchmark* b, const auto& policy) {
  b->Arg(0)->Arg(1000);
  if (disc::is_cuda_policy_v<std::decay_t<decltype(policy)>>) b->Arg(10000)->Arg(50000);
  b->Iterations(10);
});

}  // namespace map_integrate_bench

// disc::mapper::integrate per stage on a map that already holds N instances (0, 1 k, 10 k, 50 k).
// The frame is a plane 2 m ahead cut into 50 masks (a 10 x 5 grid) with random DINO and CLIP
// grids, in two shapes (the first argument):
//   0 "target": issue 7's frame, 1200x680, every pixel back-projected, 37 x 37 patch grids of
//     384 DINO channels (ViT-S/14) and 768 CLIP channels (ViT-L/14);
//   1 "light": 640x480 at stride 2, 30 x 40 grids of 64 channels (the figures before session 7).
// The map is filled by the same frame seen from cameras 10 m apart (50 new instances each); the
// timed frames look again at the first place, so every segment associates with an existing
// instance. The time must stay flat as the map grows.
#include "support/harness.hpp"

#include <disc/map/mapper.hpp>

#include <random>
#include <string>
#include <vector>

namespace map_integrate_bench {

struct frame_shape {
  int width, height, stride;
  std::uint32_t rows, cols, dino_channels, clip_channels;
  const char* name;
};
constexpr frame_shape shapes[] = {{1200, 680, 1, 37, 37, 384, 768, "target"},
                                  {640, 480, 2, 30, 40, 64, 64, "light"}};

template <class P>
struct frame {
  frame_shape s;
  disc::buffer<float, disc::memory_space_t<P>> depth, dino, clip, global;
  disc::buffer<std::int32_t, disc::memory_space_t<P>> labels;

  frame(const P& policy, const frame_shape& shape, std::uint64_t seed) : s(shape) {
    const int w = s.width, h = s.height;
    std::vector<float> d(static_cast<std::size_t>(w * h), 2.0f);
    std::vector<std::int32_t> l(static_cast<std::size_t>(w * h));
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u)
        l[static_cast<std::size_t>(v * w + u)] = 1 + (u * 10 / w) + 10 * (v * 5 / h);
    std::mt19937_64 rng(seed);
    std::normal_distribution<float> g;
    const std::size_t patches = std::size_t{s.rows} * s.cols;
    std::vector<float> f(patches * s.dino_channels), c(patches * s.clip_channels),
        gl(s.clip_channels, 0.0f);
    for (auto& x : f)
      x = g(rng);
    for (std::size_t i = 0; i < c.size(); ++i) {
      c[i] = g(rng);
      gl[i % s.clip_channels] += c[i];
    }
    depth = disc::to_buffer(policy, d);
    labels = disc::to_buffer(policy, l);
    dino = disc::to_buffer(policy, f);
    clip = disc::to_buffer(policy, c);
    global = disc::to_buffer(policy, gl);
  }
  std::uint32_t image_rows() const { return static_cast<std::uint32_t>(s.height); }
  std::uint32_t image_cols() const { return static_cast<std::uint32_t>(s.width); }
  disc::frame_input<float> input(float x) const {
    const int w = s.width, h = s.height;
    disc::frame_input<float> in;
    in.camera = {0.8f * static_cast<float>(w),
                 0.8f * static_cast<float>(w),
                 0.5f * static_cast<float>(w) - 0.5f,
                 0.5f * static_cast<float>(h) - 0.5f,
                 w,
                 h};
    in.depth = disc::depth_view::metres(depth, w, h);
    in.camera_to_world(0, 3) = x;
    in.masks = disc::frame_masks::from_labels(labels, 50, w, h);
    in.dino = {dino, {}, s.rows, s.cols, s.dino_channels, image_rows(), image_cols()};
    in.clip = {clip, global, s.rows, s.cols, s.clip_channels, image_rows(), image_cols()};
    return in;
  }
};

template <class P>
void integrate(benchmark::State& state, const P& policy) {
  const frame_shape& shape = shapes[state.range(0)];
  const auto instances = static_cast<std::size_t>(state.range(1));
  disc::mapper_config cfg;
  cfg.frontend.stride = shape.stride;
  disc::mapper<P> m(policy, cfg, shape.dino_channels, shape.clip_channels);
  const frame<P> f(policy, shape, 1);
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
  state.SetLabel(shape.name);
}

DISC_BENCH_BACKENDS(integrate, [](benchmark::internal::Benchmark* b, const auto& policy) {
  const bool cuda = disc::is_cuda_policy_v<std::decay_t<decltype(policy)>>;
  for (int shape : {0, 1})
    for (int n : {0, 1000, 10000, 50000})
      if (n <= 1000 || cuda) b->Args({shape, n});
  b->Iterations(10);
});

}  // namespace map_integrate_bench

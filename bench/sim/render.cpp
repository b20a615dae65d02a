// Ray casting 640x480 frames (depth, instance and class ids) of the benchmark-sized synthetic
// building (3 floors, 42 rooms, ~2000 objects) along its exploration trajectory, with and
// without the sensor-noise pass.
#include "support/harness.hpp"

#include <disc/sim.hpp>

#include <string>

namespace sim_render_bench {

struct world {
  disc::sim::scene scene;
  disc::sim::trajectory path;
};

inline const world& building() {
  static const world w = [] {
    world x;
    x.scene = disc::sim::generate_scene({3, 14, 50, 1});
    x.path = disc::sim::make_trajectory(x.scene);
    return x;
  }();
  return w;
}

template <class P>
void sim_render(benchmark::State& state, const P& policy) {
  const world& w = building();
  const auto rs = disc::sim::make_render_scene(policy, w.scene);
  const disc::pinhole_camera cam{525.0f, 525.0f, 319.5f, 239.5f, 640, 480};
  const bool noise = state.range(0) != 0;
  auto frame = disc::sim::render(policy, rs, cam, w.path.poses[0]);
  disc::buffer<float, disc::memory_space_t<P>> noisy(policy, cam.pixel_count());
  const disc::sim::noise_config config;
  std::size_t k = 0;
  disc_bench::timed_loop(
      state, policy, [&] { k = (k + 37) % w.path.poses.size(); },
      [&] {
        disc::sim::render(policy, rs, cam, w.path.poses[k],
                          {frame.depth.view(), frame.instance.view(), frame.class_id.view()});
        if (noise)
          disc::sim::add_sensor_noise(policy, cam, frame.depth.view(), noisy.view(), config, k);
      });
  state.counters["primitives"] = static_cast<double>(rs.primitive_count());
  state.counters["objects"] = static_cast<double>(w.scene.object_ids().size());
  state.SetLabel(noise ? "640x480 render+noise" : "640x480 render");
}

DISC_BENCH_BACKENDS(sim_render, [](benchmark::internal::Benchmark* b) {
  b->Arg(0)->Arg(1);
  b->Iterations(30);
});

}  // namespace sim_render_bench

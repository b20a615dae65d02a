// disc_large_scene: the end-to-end mapping benchmark on a large synthetic building (issue 8):
// a long trajectory through 3 floors of 14 rooms with about 2000 objects, the simulated models
// and disc::mapper, recording per frame the integrate time, memory, instances and voxels.
//
//   disc_large_scene --backend cuda --csv large_scene_cuda.csv           # 4000 frames
//   disc_large_scene --backend host --frames 400 --stride 2 --csv h.csv  # reduced, 2 cores
//   disc_large_scene --backend host --frames 20000 --sample-every 100    # soak (issue 10)
//
// Rendering, sensor noise and the simulated models run before each integrate and are timed on
// their own (sim_ms): integrate_ms is the mapper alone, between two synchronisations of the
// policy's stream. The last line is "summary: key=value ...".
#include <disc/core.hpp>
#include <disc/map/mapper.hpp>
#include <disc/sim.hpp>

#include "common/cli.hpp"
#include "large_scene/options.hpp"
#include "large_scene/stats.hpp"

#ifdef __CUDACC__
#include <cuda_profiler_api.h>
#endif

#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

namespace disc_large_scene {

using clock_type = std::chrono::steady_clock;
using disc_examples::ms_since;

constexpr float min_depth = 0.3f, max_depth = 10.0f;

/// The pose of frame f: every pose_step-th pose, back and forth along the path.
inline std::size_t pose_of(std::size_t f, std::size_t step, std::size_t poses) {
  if (poses <= 1) return 0;
  const std::size_t period = 2 * (poses - 1), k = f * step % period;
  return k < poses ? k : period - k;
}

/// Starts or stops the profiler's capture (ncu --profile-from-start off) in CUDA builds.
inline void profile(bool on) {
#ifdef __CUDACC__
  disc::check_cuda(on ? cudaProfilerStart() : cudaProfilerStop(), "disc_large_scene",
                   on ? "cudaProfilerStart" : "cudaProfilerStop");
#else
  (void)on;
#endif
}

/// One frame's simulated inputs, rendered and inferred into reused buffers.
template <class P>
class frame_source {
 public:
  using M = disc::memory_space_t<P>;
  frame_source(const P& policy, const options& o, const disc::sim::scene& s,
               const disc::pinhole_camera& cam)
      : policy_(policy),
        noise_on_(o.noise),
        cam_(cam),
        rs_(disc::sim::make_render_scene(policy, s)),
        models_(disc::sim::make_simulated_models(policy, s, {o.seed, {}, {}})),
        clean_(policy, cam.pixel_count()),
        noisy_(policy, o.noise ? cam.pixel_count() : 0),
        instance_(policy, cam.pixel_count()) {
    noise_.seed = o.seed;
  }
  const disc::sim::simulated_models<M>& models() const { return models_; }
  const disc::sim::render_scene<M>& render_scene() const { return rs_; }

  /// Renders and segments pose `pose` as frame f; the returned input refers to this object.
  template <class Integrate>
  disc::frame_stats map(const Eigen::Matrix4f& pose, std::size_t f, Integrate&& integrate) {
    disc::sim::render(policy_, rs_, cam_, pose, {clean_.view(), instance_.view(), {}});
    if (noise_on_)
      disc::sim::add_sensor_noise(policy_, cam_, clean_.view(), noisy_.view(), noise_, f);
    const auto masks = models_.segment(policy_, instance_.view(), cam_.width, cam_.height, f);
    const auto clip = models_.clip(policy_, instance_.view(), cam_.width, cam_.height, f);
    const auto dino = models_.dino(policy_, instance_.view(), cam_.width, cam_.height, f);
    disc::frame_input<float> in;
    in.camera = cam_;
    in.depth = disc::depth_view::metres(noise_on_ ? noisy_.view() : clean_.view(), cam_.width,
                                        cam_.height, min_depth, max_depth);
    in.camera_to_world = pose;
    in.masks = masks.masks();
    in.dino = dino.grid();
    in.clip = clip.grid();
    return integrate(in);
  }

 private:
  P policy_;
  bool noise_on_;
  disc::pinhole_camera cam_;
  disc::sim::render_scene<M> rs_;
  disc::sim::simulated_models<M> models_;
  disc::buffer<float, M> clean_, noisy_;
  disc::buffer<std::uint32_t, M> instance_;
  disc::sim::noise_config noise_;
};

inline void print_progress(std::size_t f, std::size_t n, const frame_row& r, double elapsed_s) {
  const std::size_t every = n >= 20 ? n / 20 : 1;
  if ((f + 1) % every != 0 && f + 1 != n) return;
  std::fprintf(stderr, "%zu/%zu frames  integrate %.1f ms  %zu instances  %zu voxels  %.0f s\n",
               f + 1, n, r.integrate_ms, r.stats.instances, r.stats.voxels, elapsed_s);
}

/// Maps every frame; returns the per-frame rows.
template <class P>
std::vector<frame_row> map_frames(const P& policy, const options& o, frame_source<P>& src,
                                  const disc::sim::trajectory& traj, disc::mapper<P>& mapper) {
  const bool cuda = disc::is_cuda_policy_v<P>;
  std::vector<frame_row> rows;
  rows.reserve(o.frames);
  const auto start = clock_type::now();
  for (std::size_t f = 0; f < o.frames; ++f) {
    frame_row row;
    row.pose = pose_of(f, o.pose_step, traj.poses.size());
    auto t = clock_type::now();
    row.stats = src.map(traj.poses[row.pose], f, [&](const disc::frame_input<float>& in) {
      policy.synchronize();  // the simulation's work is done: start the integrate clock
      row.sim_ms = ms_since(t);
      t = clock_type::now();
      const double cpu = process_cpu_ms();
      if (cuda && f == o.profile_from && o.profile_from < o.profile_to) profile(true);
      const disc::frame_stats st = mapper.integrate(in);
      policy.synchronize();
      if (cuda && f + 1 == o.profile_to && o.profile_from < o.profile_to) profile(false);
      row.integrate_ms = ms_since(t);
      row.integrate_cpu_ms = process_cpu_ms() - cpu;
      return st;
    });
    if (f % o.sample_every == 0 || f + 1 == o.frames) {
      row.rss_mib = host_rss_mib();
      row.device_mib = device_used_mib(cuda);
    }
    rows.push_back(row);
    print_progress(f, o.frames, row, ms_since(start) / 1000.0);
  }
  return rows;
}

/// The ray-cast coverage of the scene from every mapped pose (each distinct pose once), at the
/// map's voxel size and the sensor's depth range; prints it and returns the scene's fraction.
template <class P>
double print_coverage(const P& policy, const options& o, const disc::sim::scene& s,
                      const disc::sim::trajectory& traj, const std::vector<frame_row>& rows,
                      const disc::pinhole_camera& cam, float voxel_size) {
  const auto t = clock_type::now();
  std::vector<std::uint8_t> used(traj.poses.size(), 0);
  disc::sim::coverage_analysis<disc::memory_space_t<P>> a(
      policy, s, {voxel_size, o.coverage_stride, min_depth, max_depth});
  for (const auto& r : rows)
    if (!used[r.pose]++) a.observe(policy, cam, traj.poses[r.pose]);
  const auto rep = a.report(policy);
  std::size_t objects = 0, covered = 0;
  for (std::uint32_t id : s.object_ids())
    ++objects, covered += rep.fraction(id) >= 0.5;
  std::printf(
      "coverage (%llu poses, every %d-th pixel): %llu of %llu surface voxels observed (%.1f %%), "
      "%zu of %zu objects at >= 0.5; %.1f s\n",
      static_cast<unsigned long long>(rep.poses), o.coverage_stride,
      static_cast<unsigned long long>(rep.observed_total),
      static_cast<unsigned long long>(rep.surface_total), 100.0 * rep.total_fraction(), covered,
      objects, ms_since(t) / 1000.0);
  return rep.total_fraction();
}

template <class P>
int run(const P& policy, const options& o) {
  auto t = clock_type::now();
  const disc::sim::scene s = disc::sim::generate_scene({o.floors, o.rooms, o.objects, o.seed});
  const disc::sim::trajectory traj = disc::sim::make_trajectory(s);
  const float k = static_cast<float>(o.width) / 640.0f;
  const disc::pinhole_camera cam{
      525.0f * k, 525.0f * k, 0.5f * float(o.width - 1), 0.5f * float(o.height - 1),
      o.width,    o.height};
  frame_source<P> src(policy, o, s, cam);
  const auto& fc = src.models().config().features;
  disc::mapper_config cfg;
  cfg.frontend.stride = o.stride;
  for (const auto& setting : o.settings)
    disc_examples::apply_setting(cfg, setting);
  disc::mapper<P> mapper(policy, cfg, fc.dino_channels, fc.clip_channels);
  std::printf(
      "scene: %u floors x %u rooms, %zu objects, %zu instances, %zu primitives (seed %llu); "
      "trajectory %zu poses\n",
      o.floors, o.rooms, s.object_ids().size(), s.instances.size(), s.primitives.size(),
      static_cast<unsigned long long>(o.seed), traj.poses.size());
  std::printf(
      "mapping %zu frames (pose step %zu), %d x %d, stride %d, noise %s, backend %s; setup "
      "%.0f ms\n",
      o.frames, o.pose_step, o.width, o.height, o.stride, o.noise ? "on" : "off", o.backend.c_str(),
      ms_since(t));
  std::fflush(stdout);
  t = clock_type::now();
  const auto rows = map_frames(policy, o, src, traj, mapper);
  const double loop_s = ms_since(t) / 1000.0;
  double integrate_s = 0, sim_s = 0;
  for (const auto& r : rows)
    integrate_s += r.integrate_ms / 1000.0, sim_s += r.sim_ms / 1000.0;
  std::printf("loop %.1f s: integrate %.1f s, simulation %.1f s\n", loop_s, integrate_s, sim_s);
  print_timing(rows);
  print_memory(rows);
  if (!o.csv.empty()) {
    write_csv(o.csv, rows);
    std::printf("wrote %s\n", o.csv.c_str());
  }
  const double coverage =
      o.coverage_stride > 0 ? print_coverage(policy, o, s, traj, rows, cam, cfg.frontend.voxel_size)
                            : -1.0;
  const std::size_t n = rows.size();
  std::printf(
      "summary: frames=%zu median_ms=%.3f p99_ms=%.3f late_early_ratio=%.4f median_cpu_ms=%.3f "
      "instances=%zu "
      "voxels=%zu host_rss_mib=%.0f device_used_mib=%.0f coverage=%.4f backend=%s\n",
      n, quantile_ms(rows, 0, n, 0.5), quantile_ms(rows, 0, n, 0.99),
      quantile_ms(rows, n - n / 8, n, 0.5) / quantile_ms(rows, n / 8, n / 4, 0.5),
      quantile_ms(rows, 0, n, 0.5, &frame_row::integrate_cpu_ms), rows.back().stats.instances,
      rows.back().stats.voxels, rows.back().rss_mib, rows.back().device_mib, coverage,
      o.backend.c_str());
  return 0;
}

inline int main_body(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (std::string_view(argv[i]) == "--help" || std::string_view(argv[i]) == "-h") {
      std::printf("%s", usage);
      return 0;
    }
  const options o = parse_args(argc, argv);
  if (o.backend == "cuda") {
#if DISC_HAS_CUDA
    return run(disc::cuda{}, o);
#else
    throw disc::error("disc_large_scene",
                      "--backend cuda needs a CUDA build (this one is host-only)");
#endif
  }
  return run(disc::host{}, o);
}

}  // namespace disc_large_scene

int main(int argc, char** argv) {
  return disc_examples::run_main("disc_large_scene", disc_large_scene::usage,
                                 [&] { return disc_large_scene::main_body(argc, argv); });
}

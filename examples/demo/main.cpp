// disc_demo: the end-to-end DISC pipeline on a synthetic building (issue 8, item 5).
//
//   disc_demo [--floors F] [--rooms R] [--objects K] [--frames N] [--seed S] [--noise on|off]
//             [--backend host|cuda|auto] [--output DIR] [--width W --height H]
//
// Generates a seeded building, its exploration trajectory and simulated models (segmenter,
// CLIP-like and DINO-like patch grids, class text embeddings), renders every frame, maps it with
// disc::mapper, then scores the map against the ground truth. Progress goes to stderr, the
// report to stdout; its last line is "summary: key=value ...". Exit status: 0 done, 1
// disc::error (or other failure), 2 usage. docs/demo.md describes the figures.
#include <disc/core.hpp>
#include <disc/map/mapper.hpp>
#include <disc/map/query.hpp>
#include <disc/map/serialize.hpp>
#include <disc/sim.hpp>

#include "common/backend.hpp"
#include "common/cli.hpp"
#include "common/progress.hpp"
#include "demo/explain.hpp"
#include "demo/frames.hpp"
#include "demo/options.hpp"
#include "demo/quality.hpp"
#include "demo/snapshot.hpp"
#include "demo/transfer.hpp"
#include "demo/truth.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace disc_demo {

using disc_examples::device_memory_peak;
using disc_examples::host_peak_mib;
using disc_examples::ms_since;
using disc_examples::progress_bar;
using clock_type = std::chrono::steady_clock;

/// The sensor's valid range: the noise model's, applied to the clean depth too, so the mapper
/// and the ground truth see the same pixels.
constexpr float min_depth = 0.3f, max_depth = 10.0f;

/// How far a clean-depth voxel looks for its nearest map voxel when the map is resampled onto
/// the true surfaces: two voxels, the reach of the sensor's noise at 3 m. Farther ones stay
/// unclaimed (on the small scene 0.03, 0.05 and 0.1 m and no limit gave P and R within 0.014).
constexpr double surface_radius = 0.05;

/// The instance-merge gates of the demo. Two established instances merging is final, so it asks
/// more of DINO than one segment joining an instance: whenever the segmenter merges a small
/// object's mask into its support's, the merged segment's descriptor passes a 0.5 gate with both
/// (docs/demo.md, session 18: on the CUDA default recall 0.82 -> 0.93, precision 0.953 -> 0.944).
constexpr float demo_merge_dino = 0.85f;

/// The mapper settings of the demo: the library's defaults (2.5 cm voxels, ConceptGraphs' and
/// BBQ's thresholds) except the merge gates and the back-projection stride, 2 on the host by
/// default so that the default run fits a small CPU. `--set` overrides any of them.
inline disc::mapper_config demo_config(const options& o) {
  disc::mapper_config c;
  c.merge_dino = c.final_dino = demo_merge_dino;
  c.frontend.stride = o.stride;
  if (o.min_voxel_hits > 0) c.min_voxel_hits = static_cast<std::uint16_t>(o.min_voxel_hits);
  for (const auto& s : o.settings)
    disc_examples::apply_setting(c, s);
  return c;
}

/// `n` pose indices spread evenly over `poses` poses (all of them when n >= poses).
inline std::vector<std::size_t> pick_poses(std::size_t poses, std::size_t n) {
  std::vector<std::size_t> out;
  if (n >= poses) n = poses;
  for (std::size_t f = 0; f < n; ++f)
    out.push_back(f * poses / n);
  return out;
}

/// Everything the frame loop produces.
template <class P>
struct mapped_scene {
  disc::mapper<P> mapper;
  truth_accumulator truth;     ///< from the clean depth: the surfaces' true voxels
  truth_accumulator measured;  ///< the depth the mapper got where it measures a surface
  std::vector<frame_row> rows;
  device_memory_peak device;
  std::vector<float> text;  ///< class text embeddings, class_count x CLIP channels
};

/// Renders, simulates and integrates every picked pose.
template <class P>
mapped_scene<P> map_scene(const P& policy, const options& o, const disc::sim::scene& s,
                          const disc::sim::trajectory& traj, const std::vector<std::size_t>& poses,
                          const disc::pinhole_camera& cam) {
  using M = disc::memory_space_t<P>;
  const auto rs = disc::sim::make_render_scene(policy, s);
  const auto models = disc::sim::make_simulated_models(policy, s, {o.seed, {}, {}});
  const auto& fc = models.config().features;
  const disc::mapper_config cfg = demo_config(o);
  const auto coder = voxel_coder::of(s, cfg.frontend.voxel_size);
  mapped_scene<P> out{disc::mapper<P>(policy, cfg, fc.dino_channels, fc.clip_channels),
                      truth_accumulator(coder, min_depth, max_depth),
                      truth_accumulator(coder, min_depth, max_depth, cfg.frontend.stride),
                      {},
                      {},
                      models.text_embeddings()};
  const std::size_t n = cam.pixel_count();
  disc::buffer<float, M> clean(policy, n), noisy(policy, o.noise ? n : 0);
  disc::buffer<std::uint32_t, M> instance(policy, n);
  disc::sim::noise_config noise;
  noise.seed = o.seed;
  progress_bar bar(poses.size());
  out.device.sample();
  for (std::size_t f = 0; f < poses.size(); ++f) {
    frame_row row;
    row.pose = poses[f];
    const Eigen::Matrix4f& pose = traj.poses[poses[f]];
    auto t = clock_type::now();
    disc::sim::render(policy, rs, cam, pose, {clean.view(), instance.view(), {}});
    if (o.noise) disc::sim::add_sensor_noise(policy, cam, clean.view(), noisy.view(), noise, f);
    policy.synchronize();
    row.render_ms = ms_since(t);
    t = clock_type::now();
    const auto masks = models.segment(policy, instance.view(), cam.width, cam.height, f);
    const auto clip = models.clip(policy, instance.view(), cam.width, cam.height, f);
    const auto dino = models.dino(policy, instance.view(), cam.width, cam.height, f);
    policy.synchronize();
    row.models_ms = ms_since(t);
    disc::frame_input<float> in;
    in.camera = cam;
    in.depth = disc::depth_view::metres(o.noise ? noisy.view() : clean.view(), cam.width,
                                        cam.height, min_depth, max_depth);
    in.camera_to_world = pose;
    in.masks = masks.masks();
    in.dino = dino.grid();
    in.clip = clip.grid();
    t = clock_type::now();
    row.stats = out.mapper.integrate(in);
    policy.synchronize();
    row.integrate_ms = ms_since(t);
    t = clock_type::now();
    out.truth.add_frame(policy, cam, pose, clean.view(), instance.view());
    out.measured.add_frame(
        policy, cam, pose, in.depth.f32, instance.view(),
        {o.noise ? disc::view<const float>(clean.view()) : disc::view<const float>{}, noise,
         cam.fx});
    row.truth_ms = ms_since(t);
    out.device.sample();
    out.rows.push_back(row);
    bar.update(f + 1, row.stats.instances);
  }
  return out;
}

/// Labels of every predicted entry: the best class text among those not excluded (-1: none).
template <class P, class M>
std::vector<std::int32_t> labels_of(const P& policy, const disc::instance_map<M>& map,
                                    const predicted_instances& pred,
                                    const disc::buffer<float, M>& text,
                                    const std::vector<std::int32_t>& excluded) {
  std::vector<std::uint8_t> flags(disc::sim::class_count, 0);
  for (std::int32_t c : excluded)
    flags[static_cast<std::size_t>(c)] = 1;
  const auto fb = disc::to_buffer(policy, flags);
  const auto [best, score] = disc::label_instances(policy, map, text.view(), fb.view());
  const auto host = disc::to_host(policy, best);
  std::vector<std::int32_t> out;
  for (std::uint32_t id : pred.ids)
    out.push_back(host[id] < disc::sim::class_count ? static_cast<std::int32_t>(host[id]) : -1);
  return out;
}

/// Instance figures against one ground truth.
struct instance_scores {
  match_scores objects, all;
};

struct quality_report {
  instance_scores surface;   ///< the map resampled onto the clean-depth truth: the headline
  instance_scores measured;  ///< against the measured truth
  disc::eval::semseg_scores semseg;
  std::size_t gt_pairs = 0, measured_pairs = 0;
};

inline instance_scores score_instances(const predicted_instances& pred, const voxel_coder& coder,
                                       const std::vector<std::uint64_t>& codes,
                                       const std::vector<double>& coverage, const selections& sel) {
  const auto observed = observed_counts(coder, codes);
  const auto pairs = overlaps(pred, coder, codes);
  return {match_instances(pred, pairs, observed, coverage, sel.pred_obj, sel.gt_obj),
          match_instances(pred, pairs, observed, coverage, sel.pred_all, sel.gt_all)};
}

/// Scores the map against the ground truth.
template <class P>
quality_report evaluate(const P& policy, const disc::sim::scene& s, mapped_scene<P>& ms,
                        const std::vector<double>& coverage, bool explain) {
  const auto& codes = ms.truth.codes();
  const voxel_coder& coder = ms.truth.coder();
  const auto& map = ms.mapper.map();
  const auto pred = predicted_of(policy, map);
  const auto text = disc::to_buffer(policy, ms.text);
  const auto structural = structural_classes();
  const auto label_any = labels_of(policy, map, pred, text, {0});
  const auto label_obj = labels_of(policy, map, pred, text, structural);
  const selections sel = select(s, coder.radix, label_any);
  quality_report q;
  q.gt_pairs = codes.size();
  const auto moved = transfer_to_truth(policy, pred, coder, codes, surface_radius);
  q.surface = score_instances(moved, coder, codes, coverage, sel);
  const auto& measured = ms.measured.codes();
  q.measured_pairs = measured.size();
  q.measured = score_instances(pred, coder, measured, coverage, sel);
  if (explain)
    explain_matching(s, moved, overlaps(moved, coder, codes), observed_counts(coder, codes),
                     coverage, label_any, sel, q.surface.objects);
  const auto cm = semantic_confusion(policy, s, coder, codes, pred, label_obj);
  q.semseg = disc::eval::semseg_scores_of(cm, {disc::eval::protocol::conceptgraphs, structural});
  return q;
}

inline void print_matches(const char* what, const match_scores& m) {
  std::printf(
      "%s: %zu predicted, %zu ground truth (%zu with coverage >= 0.5), %zu matched "
      "(mean IoU %.3f)\n  precision %.4f  recall %.4f  recall_all %.4f\n",
      what, m.predicted, m.gt, m.gt_covered, m.matches, m.mean_iou, m.precision(), m.recall(),
      m.recall_all());
}

/// Ray-cast coverage of every instance from the mapped poses (disc::sim::coverage_analysis), in
/// the sensor's depth range; prints the scene's totals and returns the fraction per instance id.
template <class P>
std::vector<double> coverage_of(const P& policy, const options& o, const disc::sim::scene& s,
                                const disc::sim::trajectory& traj,
                                const std::vector<std::size_t>& poses,
                                const disc::pinhole_camera& cam) {
  const auto t = clock_type::now();
  const disc::sim::coverage_config c{demo_config(o).frontend.voxel_size, o.coverage_stride,
                                     min_depth, max_depth};
  disc::sim::coverage_analysis<disc::memory_space_t<P>> a(policy, s, c);
  for (std::size_t p : poses)
    a.observe(policy, cam, traj.poses[p]);
  const auto r = a.report(policy);
  std::vector<double> out(r.surface.size());
  std::size_t objects = 0, covered = 0;
  for (std::size_t id = 0; id < out.size(); ++id) {
    out[id] = r.fraction(id);
    if (id == 0 || disc::sim::is_structural(s.class_of(std::uint32_t(id)))) continue;
    ++objects;
    covered += out[id] >= 0.5;
  }
  std::printf(
      "coverage (rays from the %zu mapped poses through every %d-th pixel, depth [%.1f, %.0f] m): "
      "%llu of %llu surface voxels observed (%.1f %%), %zu of %zu objects at >= 0.5 (%.0f ms)\n",
      poses.size(), o.coverage_stride, double(min_depth), double(max_depth),
      static_cast<unsigned long long>(r.observed_total),
      static_cast<unsigned long long>(r.surface_total), 100.0 * r.total_fraction(), covered,
      objects, ms_since(t));
  return out;
}

/// Maps, evaluates and reports on `policy`; returns the exit status.
template <class P>
int run(const P& policy, const options& o, const std::string& backend) {
  auto t = clock_type::now();
  const disc::sim::scene s = disc::sim::generate_scene({o.floors, o.rooms, o.objects, o.seed});
  const disc::sim::trajectory traj = disc::sim::make_trajectory(s);
  const auto poses = pick_poses(traj.poses.size(), o.frames);
  const float k = static_cast<float>(o.width) / 640.0f;
  const disc::pinhole_camera cam{
      525.0f * k, 525.0f * k, 0.5f * float(o.width - 1), 0.5f * float(o.height - 1),
      o.width,    o.height};
  std::printf(
      "scene: %u floors x %u rooms, %zu objects, %zu instances, %zu primitives (seed %llu)\n",
      o.floors, o.rooms, s.object_ids().size(), s.instances.size(), s.primitives.size(),
      static_cast<unsigned long long>(o.seed));
  std::printf(
      "trajectory: %zu poses; mapping %zu frames (every %.2f poses), %d x %d, stride %d, "
      "noise %s, backend %s\n",
      traj.poses.size(), poses.size(), double(traj.poses.size()) / double(poses.size()), o.width,
      o.height, o.stride, o.noise ? "on" : "off", backend.c_str());
  if (o.host_defaults)
    std::printf(
        "host backend: --frames %zu --stride %d unless given, to fit a small CPU (the CUDA "
        "defaults are 2000 frames at stride 1)\n",
        host_default_frames, host_default_stride);
  std::printf("setup: %.0f ms\n", ms_since(t));
  std::fflush(stdout);
  t = clock_type::now();
  auto ms = map_scene(policy, o, s, traj, poses, cam);
  const double loop_ms = ms_since(t);
  t = clock_type::now();
  const auto fin = ms.mapper.finalize();
  policy.synchronize();
  const double finalize_ms = ms_since(t);
  std::printf(
      "mapped %zu frames in %.1f s (%.2f fps overall); finalize: %zu merged, %zu voxels pruned, "
      "%zu dropped, %zu instances (%.0f ms)\n",
      poses.size(), loop_ms / 1000, 1000.0 * double(poses.size()) / loop_ms, fin.merged,
      fin.pruned_voxels, fin.dropped, fin.instances, finalize_ms);
  print_timing(ms.rows);
  ms.device.sample();
  std::printf("peak memory: host %.0f MiB (VmHWM)", host_peak_mib());
  if (ms.device.peak_mib >= 0)
    std::printf(", device %.0f MiB in use at peak (%.0f MiB above the start)", ms.device.peak_mib,
                ms.device.peak_mib - ms.device.baseline_mib);
  std::printf("\n");
  const auto coverage = coverage_of(policy, o, s, traj, poses, cam);
  t = clock_type::now();
  const quality_report q = evaluate(policy, s, ms, coverage, o.explain);
  std::printf(
      "ground truth: %zu observed (voxel, instance) pairs from the clean depth, %zu from "
      "the measured depth; evaluation %.0f ms\n",
      q.gt_pairs, q.measured_pairs, ms_since(t));
  std::printf(
      "instances on the true surfaces (every clean-depth voxel takes the instances of the "
      "nearest map voxel within %.2f m):\n",
      surface_radius);
  print_matches("objects", q.surface.objects);
  print_matches("all instances (objects, walls, floors, ceilings, stairs)", q.surface.all);
  std::printf(
      "instances against the measured truth (the depth the mapper got where it measures a "
      "surface, true labels):\n");
  print_matches("objects", q.measured.objects);
  print_matches("all instances", q.measured.all);
  std::printf(
      "semantics (ConceptGraphs protocol, %zu classes, structure excluded): mAcc %.4f  "
      "mIoU %.4f  fmIoU %.4f\n",
      q.semseg.classes_counted, q.semseg.macc, q.semseg.miou, q.semseg.fmiou);
  if (!o.output.empty()) {
    const std::filesystem::path dir(o.output);
    std::filesystem::create_directories(dir);
    disc::save_map(policy, ms.mapper.map(), ms.mapper.frames(), dir / "map.discmap");
    disc::export_map_ply(policy, ms.mapper.map(), dir / "map.ply", disc::map_colouring::instance);
    write_csv(dir / "frames.csv", ms.rows);
    std::printf("wrote %s/{map.discmap, map.ply, frames.csv}\n", o.output.c_str());
  }
  if (!o.snapshot.empty()) {
    const auto pred = predicted_of(policy, ms.mapper.map());
    disc::io::write_color_png(o.snapshot, render_snapshot(pred, ms.mapper.map().voxel_size()));
    std::printf("wrote %s\n", o.snapshot.c_str());
  }
  const double ms_per_frame = mean_of(ms.rows, [](const frame_row& r) { return r.integrate_ms; });
  std::printf(
      "summary: frames=%zu instances=%zu gt_instances=%zu precision=%.4f recall=%.4f "
      "recall_all=%.4f precision_measured=%.4f recall_measured=%.4f mAcc=%.4f fmIoU=%.4f "
      "mIoU=%.4f ms_per_frame=%.2f backend=%s\n",
      poses.size(), fin.instances, q.surface.objects.gt, q.surface.objects.precision(),
      q.surface.objects.recall(), q.surface.objects.recall_all(), q.measured.objects.precision(),
      q.measured.objects.recall(), q.semseg.macc, q.semseg.fmiou, q.semseg.miou, ms_per_frame,
      backend.c_str());
  return 0;
}

inline int main_body(int argc, char** argv) {
  if (disc_examples::help_requested(argc, argv, usage)) return 0;
  options o = parse_args(argc, argv);
  const std::string backend = disc_examples::resolve_backend("disc_demo", o.backend);
  const bool host = backend == "host";
  o.host_defaults = host && (!o.frames_given || o.stride == 0);
  if (host && !o.frames_given) o.frames = host_default_frames;
  if (o.stride == 0) o.stride = host ? host_default_stride : 1;
  return disc_examples::with_policy(backend,
                                    [&](const auto& policy) { return run(policy, o, backend); });
}

}  // namespace disc_demo

int main(int argc, char** argv) {
  return disc_examples::run_main("disc_demo", disc_demo::usage,
                                 [&] { return disc_demo::main_body(argc, argv); });
}

// disc_replay: maps a real RGB-D sequence with disc::mapper (issue 9).
//
//   disc_replay ROOT --format replica|scannet|tum|7scenes [--inference DIR] [--stride N]
//               [--max-frames N] [--backend host|cuda|auto] [--pixel-stride S] [--no-finalize]
//               [--output MAP]
//
// Reads the sequence through disc::io::open_dataset and, per mapped frame, the caller's model
// outputs from DIR (disc/io/datasets/inference.hpp), or masks from the geometric segmenter with
// constant features when DIR is not given. Per-frame statistics go to stdout, a progress bar to
// stderr; the last line is "summary: frames=... instances=... voxels=... ms_per_frame=...
// backend=...". Exit status: 0 done, 1 disc::error (or other failure), 2 usage.
#include <disc/io/dataset.hpp>
#include <disc/map/mapper.hpp>
#include <disc/map/serialize.hpp>

#include "common/backend.hpp"
#include "common/cli.hpp"
#include "common/progress.hpp"
#include "replay/frames.hpp"
#include "replay/options.hpp"

#include <chrono>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

namespace disc_replay {

using clock_type = std::chrono::steady_clock;
using disc_examples::ms_since;

/// The dataset positions to map: every stride-th frame, at most max_frames of them.
inline std::vector<std::size_t> pick_frames(std::size_t count, const options& o) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < count && (o.max_frames == 0 || out.size() < o.max_frames);
       i += o.stride)
    out.push_back(i);
  return out;
}

inline void print_frame(std::size_t n, std::size_t total, const disc::io::frame_info& info,
                        const disc::frame_stats& s, double read_ms, double integrate_ms) {
  std::printf(
      "frame %zu/%zu id=%lld: masks=%zu kept=%zu used=%zu active=%zu pairs=%zu unions=%zu "
      "associated=%zu new=%zu merged=%zu instances=%zu voxels=%zu read_ms=%.1f "
      "integrate_ms=%.1f\n",
      n, total, static_cast<long long>(info.id), s.masks, s.segments_kept, s.segments_used,
      s.active, s.overlapping_pairs, s.unions, s.associated, s.new_instances, s.merged, s.instances,
      s.voxels, read_ms, integrate_ms);
}

/// What the frame loop did.
struct replay_totals {
  std::size_t mapped = 0, skipped = 0;
  double integrate_ms = 0, read_ms = 0;
};

/// Maps the picked frames into `m` (created from the first frame's channel counts).
template <class P>
replay_totals map_frames(const P& policy, const options& o, const disc::io::dataset& data,
                         const std::vector<std::size_t>& picked,
                         std::optional<disc::mapper<P>>& m) {
  disc::mapper_config cfg;
  cfg.frontend.stride = o.pixel_stride;
  replay_totals t;
  disc_examples::progress_bar bar(picked.size());
  for (std::size_t n = 0; n < picked.size(); ++n) {
    const disc::io::frame_info& info = data.info(picked[n]);
    if (!info.pose_valid) {
      std::printf("frame %zu/%zu id=%lld: skipped: %s\n", n + 1, picked.size(),
                  static_cast<long long>(info.id), info.pose_problem.c_str());
      ++t.skipped;
      bar.update(n + 1, m ? m->map().alive_count() : 0);
      continue;
    }
    auto start = clock_type::now();
    const auto f = load_frame(policy, data, picked[n], o.inference);
    const double read_ms = ms_since(start);
    if (!m) m.emplace(policy, cfg, f.dino_channels, f.clip_channels);
    start = clock_type::now();
    const disc::frame_stats s = m->integrate(f.input());
    policy.synchronize();
    const double integrate_ms = ms_since(start);
    print_frame(n + 1, picked.size(), info, s, read_ms, integrate_ms);
    t.read_ms += read_ms;
    t.integrate_ms += integrate_ms;
    ++t.mapped;
    bar.update(n + 1, s.instances);
  }
  return t;
}

template <class P>
int run(const P& policy, const options& o, const std::string& backend) {
  const disc::io::dataset data = disc::io::open_dataset(o.root, o.format);
  for (const std::string& note : data.notes())
    std::printf("note: %s\n", note.c_str());
  const auto picked = pick_frames(data.frame_count(), o);
  const auto& cam = data.camera();
  std::printf(
      "dataset: %s %s, %zu frames (%zu with a valid pose), %d x %d; mapping %zu (stride %zu), "
      "pixel stride %d, masks from %s, backend %s\n",
      disc::io::to_string(data.format()), o.root.c_str(), data.frame_count(),
      data.valid_pose_count(), cam.width, cam.height, picked.size(), o.stride, o.pixel_stride,
      o.inference.empty() ? "depth_segments (constant features)" : o.inference.c_str(),
      backend.c_str());
  std::fflush(stdout);
  std::optional<disc::mapper<P>> m;
  const replay_totals t = map_frames(policy, o, data, picked, m);
  if (!m) throw disc::error("disc_replay", "no frame with a valid pose was mapped");
  std::printf("mapped %zu frames, skipped %zu; reading %.0f ms, integrating %.0f ms\n", t.mapped,
              t.skipped, t.read_ms, t.integrate_ms);
  if (o.finalize) {
    const auto fin = m->finalize();
    std::printf("finalize: %zu merged, %zu dropped, %zu instances\n", fin.merged, fin.dropped,
                fin.instances);
  }
  if (!o.output.empty()) {
    disc::save_map(policy, m->map(), m->frames(), o.output);
    std::printf("wrote %s\n", o.output.c_str());
  }
  std::printf("summary: frames=%zu instances=%zu voxels=%zu ms_per_frame=%.2f backend=%s\n",
              t.mapped, m->map().alive_count(), m->map().voxel_count(),
              t.integrate_ms / static_cast<double>(t.mapped), backend.c_str());
  return 0;
}

inline int main_body(int argc, char** argv) {
  if (disc_examples::help_requested(argc, argv, usage)) return 0;
  options o = parse_args(argc, argv);
  const std::string backend = disc_examples::resolve_backend("disc_replay", o.backend);
  if (o.pixel_stride == 0) o.pixel_stride = backend == "host" ? host_default_pixel_stride : 1;
  return disc_examples::with_policy(backend,
                                    [&](const auto& policy) { return run(policy, o, backend); });
}

}  // namespace disc_replay

int main(int argc, char** argv) {
  return disc_examples::run_main("disc_replay", disc_replay::usage,
                                 [&] { return disc_replay::main_body(argc, argv); });
}

// disc_demo's per-frame figures: frames.csv and the timing table.
#pragma once

#include <disc/core/error.hpp>
#include <disc/map/mapper_config.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <utility>
#include <vector>

namespace disc_demo {

/// One frame's figures, for frames.csv and the totals.
struct frame_row {
  std::size_t pose = 0;
  disc::frame_stats stats;
  double integrate_ms = 0, render_ms = 0, models_ms = 0, truth_ms = 0;
};

inline void write_csv(const std::filesystem::path& file, const std::vector<frame_row>& rows) {
  std::ofstream out(file);
  disc::require(static_cast<bool>(out), "disc_demo", "cannot write " + file.string());
  out << "frame,pose,masks,segments_kept,segments_used,active,overlapping_pairs,unions,"
         "associated,new_instances,merged,instances,voxels,frontend_ms,features_ms,"
         "broad_phase_ms,overlap_ms,update_ms,integrate_ms,render_ms,models_ms,truth_ms\n";
  for (std::size_t f = 0; f < rows.size(); ++f) {
    const auto& r = rows[f];
    const auto& s = r.stats;
    out << f << ',' << r.pose << ',' << s.masks << ',' << s.segments_kept << ',' << s.segments_used
        << ',' << s.active << ',' << s.overlapping_pairs << ',' << s.unions << ',' << s.associated
        << ',' << s.new_instances << ',' << s.merged << ',' << s.instances << ',' << s.voxels << ','
        << s.time.frontend_ms << ',' << s.time.features_ms << ',' << s.time.broad_phase_ms << ','
        << s.time.overlap_ms << ',' << s.time.update_ms << ',' << r.integrate_ms << ','
        << r.render_ms << ',' << r.models_ms << ',' << r.truth_ms << '\n';
  }
  disc::require(static_cast<bool>(out), "disc_demo", "writing " + file.string() + " failed");
}

/// Mean of a per-frame figure.
template <class F>
double mean_of(const std::vector<frame_row>& rows, F f) {
  double sum = 0;
  for (const auto& r : rows)
    sum += f(r);
  return rows.empty() ? 0.0 : sum / static_cast<double>(rows.size());
}

inline void print_timing(const std::vector<frame_row>& rows) {
  std::printf("time per frame (ms, mean over %zu frames):\n", rows.size());
  std::printf("  render + sensor noise   %8.2f  (simulation, not counted)\n",
              mean_of(rows, [](const frame_row& r) { return r.render_ms; }));
  std::printf("  models (seg+clip+dino)  %8.2f  (simulated inference, not counted)\n",
              mean_of(rows, [](const frame_row& r) { return r.models_ms; }));
  std::printf("  ground truth            %8.2f  (evaluation, not counted)\n",
              mean_of(rows, [](const frame_row& r) { return r.truth_ms; }));
  std::printf("  mapper integrate        %8.2f  = ms_per_frame\n",
              mean_of(rows, [](const frame_row& r) { return r.integrate_ms; }));
  const std::pair<const char*, double disc::stage_times::*> stages[] = {
      {"front end", &disc::stage_times::frontend_ms},
      {"features", &disc::stage_times::features_ms},
      {"broad phase", &disc::stage_times::broad_phase_ms},
      {"overlap + decisions", &disc::stage_times::overlap_ms},
      {"map update", &disc::stage_times::update_ms}};
  for (const auto& [name, field] : stages)
    std::printf("    %-21s %8.2f\n", name,
                mean_of(rows, [&](const frame_row& r) { return r.stats.time.*field; }));
}

}  // namespace disc_demo

// disc_large_scene's per-frame record, memory readings and summary statistics.
#pragma once

#include <disc/core/config.hpp>
#include <disc/core/error.hpp>
#include <disc/map/mapper_config.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <ctime>

#if DISC_HAS_CUDA
#include <cuda_runtime.h>
#endif

namespace disc_large_scene {

/// The process's resident set now (VmRSS) in MiB, or -1 where /proc is unavailable.
inline double host_rss_mib() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return -1;
}

/// Device memory in use (total - free, every process on the device) in MiB; -1 on the host
/// backend or when the query fails.
inline double device_used_mib(bool cuda) {
#if DISC_HAS_CUDA
  std::size_t free = 0, total = 0;
  if (cuda && cudaMemGetInfo(&free, &total) == cudaSuccess)
    return static_cast<double>(total - free) / (1024.0 * 1024.0);
#endif
  (void)cuda;
  return -1;
}

/// CPU time of the whole process (all threads) in milliseconds: on a shared machine it is
/// steadier than wall time, which other processes' load inflates.
inline double process_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

struct frame_row {
  std::size_t pose = 0;
  double integrate_ms = 0, sim_ms = 0;
  double integrate_cpu_ms = 0;           ///< process CPU time during integrate (host threads)
  double rss_mib = -1, device_mib = -1;  ///< -1: not sampled this frame
  disc::frame_stats stats;
};

inline void write_csv(const std::string& file, const std::vector<frame_row>& rows) {
  std::ofstream out(file);
  disc::require(static_cast<bool>(out), "disc_large_scene", "cannot write " + file);
  out << "frame,pose,integrate_ms,integrate_cpu_ms,sim_ms,instances,voxels,host_rss_mib,device_"
         "used_mib,"
         "frontend_ms,features_ms,broad_phase_ms,overlap_ms,update_ms,segments_used,active\n";
  const auto mem = [](double v) {
    return v < 0 ? std::string() : std::to_string(v);
  };
  for (std::size_t f = 0; f < rows.size(); ++f) {
    const auto& r = rows[f];
    const auto& t = r.stats.time;
    out << f << ',' << r.pose << ',' << r.integrate_ms << ',' << r.integrate_cpu_ms << ','
        << r.sim_ms << ',' << r.stats.instances << ',' << r.stats.voxels << ',' << mem(r.rss_mib)
        << ',' << mem(r.device_mib) << ',' << t.frontend_ms << ',' << t.features_ms << ','
        << t.broad_phase_ms << ',' << t.overlap_ms << ',' << t.update_ms << ','
        << r.stats.segments_used << ',' << r.stats.active << '\n';
  }
  disc::require(static_cast<bool>(out), "disc_large_scene", "writing " + file + " failed");
}

/// The q-quantile (nearest rank) of a per-frame time (default: integrate wall time) over frames
/// [first, last).
inline double quantile_ms(const std::vector<frame_row>& rows, std::size_t first, std::size_t last,
                          double q, double frame_row::*field = &frame_row::integrate_ms) {
  last = std::min(last, rows.size());
  if (first >= last) return NAN;
  std::vector<double> v;
  for (std::size_t f = first; f < last; ++f)
    v.push_back(rows[f].*field);
  const auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size()))) - 1;
  const auto at = v.begin() + static_cast<std::ptrdiff_t>(std::min(k, v.size() - 1));
  std::nth_element(v.begin(), at, v.end());
  return *at;
}

/// Prints median, p99 and the late-over-early median ratio: frames [7N/8, N) over [N/8, N/4),
/// which is frames 3500-4000 over 500-1000 for the 4000-frame run.
inline void print_timing(const std::vector<frame_row>& rows) {
  const std::size_t n = rows.size();
  const double median = quantile_ms(rows, 0, n, 0.5), p99 = quantile_ms(rows, 0, n, 0.99);
  const double early = quantile_ms(rows, n / 8, n / 4, 0.5);
  const double late = quantile_ms(rows, n - n / 8, n, 0.5);
  std::printf(
      "integrate: median %.2f ms (%.1f fps), p99 %.2f ms; process CPU time median %.2f ms\n",
      median, 1000.0 / median, p99, quantile_ms(rows, 0, n, 0.5, &frame_row::integrate_cpu_ms));
  std::printf("median of frames [%zu, %zu) %.2f ms, of [%zu, %zu) %.2f ms: late/early ratio %.3f\n",
              n / 8, n / 4, early, n - n / 8, n, late, late / early);
}

/// The first and last memory samples, and the growth per map voxel between them.
inline void print_memory(const std::vector<frame_row>& rows) {
  const frame_row *first = nullptr, *last = nullptr;
  for (const auto& r : rows)
    if (r.rss_mib >= 0) {
      if (!first) first = &r;
      last = &r;
    }
  if (!first) return;
  const double dv = double(last->stats.voxels) - double(first->stats.voxels);
  std::printf("memory: host RSS %.0f -> %.0f MiB", first->rss_mib, last->rss_mib);
  if (last->device_mib >= 0)
    std::printf(", device in use %.0f -> %.0f MiB", first->device_mib, last->device_mib);
  std::printf("; map %zu -> %zu voxels, %zu -> %zu instances", first->stats.voxels,
              last->stats.voxels, first->stats.instances, last->stats.instances);
  const double grown =
      last->device_mib >= 0 ? last->device_mib - first->device_mib : last->rss_mib - first->rss_mib;
  if (dv > 0) std::printf("; %.0f bytes per added voxel", grown * 1024.0 * 1024.0 / dv);
  std::printf("\n");
}

}  // namespace disc_large_scene

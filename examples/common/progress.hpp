// The examples' progress bar (stderr) and memory readings (host peak RSS, CUDA device memory).
#pragma once

#include <disc/core/config.hpp>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>

#if DISC_HAS_CUDA
#include <cuda_runtime.h>
#endif

namespace disc_examples {

/// The process's peak resident set (VmHWM) in MiB, or -1 where /proc is unavailable.
inline double host_peak_mib() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return -1;
}

/// Peak device memory in use (total - free, all processes on the device) over the samples.
struct device_memory_peak {
  double baseline_mib = -1, peak_mib = -1;
  void sample() {
#if DISC_HAS_CUDA
    std::size_t free = 0, total = 0;
    if (cudaMemGetInfo(&free, &total) != cudaSuccess) return;
    const double used = static_cast<double>(total - free) / (1024.0 * 1024.0);
    if (baseline_mib < 0) baseline_mib = used;
    peak_mib = std::max(peak_mib, used);
#endif
  }
};

/// A one-line progress bar on stderr, redrawn at most every 0.2 s on a terminal; elsewhere
/// (a log file) one line per tenth of the run.
class progress_bar {
 public:
  explicit progress_bar(std::size_t total) : total_(total), tty_(isatty(STDERR_FILENO) != 0) {}

  /// Redraws with `done` of the frames finished and the map's current instance count.
  void update(std::size_t done, std::size_t instances) {
    const auto now = std::chrono::steady_clock::now();
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const bool last = done == total_;
    if (tty_) {
      if (!last && std::chrono::duration<double>(now - drawn_).count() < 0.2) return;
    } else {
      const std::size_t tenth = total_ >= 10 ? total_ / 10 : 1;
      if (!last && done % tenth != 0) return;
    }
    drawn_ = now;
    constexpr int width = 30;
    const int filled = total_ ? static_cast<int>(width * done / total_) : width;
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.resize(width, '.');
    const double fps = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
    std::fprintf(stderr, "%s[%s] %zu/%zu frames  %.1f fps  %zu instances  %.0f s%s",
                 tty_ ? "\r" : "", bar.c_str(), done, total_, fps, instances, elapsed,
                 tty_ && !last ? "" : "\n");
    std::fflush(stderr);
  }

 private:
  std::size_t total_;
  bool tty_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now(), drawn_{};
};

}  // namespace disc_examples

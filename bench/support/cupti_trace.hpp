// A CUPTI activity tracer for the GPU machine, which has no Nsight Systems: it records the
// kernels, copies, memsets, synchronisations and runtime API calls issued between trace::on()
// and trace::off() (one window, e.g. one integrate), and trace::dump() writes their counts and
// times per window, so fixed per-frame costs (launches, host round trips) can be counted.
// Not part of any CMake target (it needs CUPTI, -lcupti): bench/support/trace_large_scene.sh
// builds disc_large_scene with it. Not yet run on a GPU (session 10); without one, CUPTI cannot
// enable activity records and the tracer exits with that error.
#pragma once
#include <cupti.h>
#include <cxxabi.h>
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

namespace trace {
struct agg {
  unsigned long long count = 0, ns = 0, bytes = 0;
};
inline std::map<std::string, agg> kernels, copies, apis, syncs;
inline unsigned long long windows = 0, window_ns = 0;
inline uint64_t t_on = 0;
// The first window's records in time order (dump's timeline): where the GPU idles between
// kernels and what the CPU does meanwhile.
struct event {
  uint64_t start, end;
  char kind;  // k kernel, c copy, m memset, s sync, r runtime call
  std::string name;
};
inline std::vector<event> first_window;
inline uint64_t first_on = 0, first_off = 0;
inline void keep(uint64_t start, uint64_t end, char kind, const std::string& name) {
  if (first_off != 0 && start >= first_on && start < first_off)
    first_window.push_back({start, end, kind, name});
}

// A report of zeros from a tracer that never started would read as "no launches": fail loudly.
inline void check(CUptiResult r, const char* what) {
  if (r == CUPTI_SUCCESS) return;
  const char* msg = nullptr;
  cuptiGetResultString(r, &msg);
  std::fprintf(stderr, "cupti_trace: %s failed: %s\n", what, msg ? msg : "?");
  std::exit(1);
}

inline std::string demangle(const char* n) {
  int st = 0;
  char* d = abi::__cxa_demangle(n, nullptr, nullptr, &st);
  std::string s = st == 0 && d ? d : n;
  std::free(d);
  return s;
}
inline void CUPTIAPI buf_req(uint8_t** b, size_t* size, size_t* maxr) {
  *size = 8 << 20;
  *b = static_cast<uint8_t*>(std::aligned_alloc(8, *size));
  *maxr = 0;
}
inline void CUPTIAPI buf_done(CUcontext, uint32_t, uint8_t* b, size_t, size_t valid) {
  CUpti_Activity* r = nullptr;
  while (cuptiActivityGetNextRecord(b, valid, &r) == CUPTI_SUCCESS) {
    switch (r->kind) {
      case CUPTI_ACTIVITY_KIND_CONCURRENT_KERNEL: {
        auto* k = reinterpret_cast<CUpti_ActivityKernel10*>(r);
        const std::string n = demangle(k->name);
        auto& a = kernels[n];
        a.count++, a.ns += k->end - k->start;
        keep(k->start, k->end, 'k', n);
        break;
      }
      case CUPTI_ACTIVITY_KIND_MEMCPY: {
        auto* m = reinterpret_cast<CUpti_ActivityMemcpy6*>(r);
        auto& a = copies["memcpy kind " + std::to_string(m->copyKind)];
        a.count++, a.ns += m->end - m->start, a.bytes += m->bytes;
        keep(m->start, m->end, 'c', std::to_string(m->bytes) + " B");
        break;
      }
      case CUPTI_ACTIVITY_KIND_MEMSET: {
        auto* m = reinterpret_cast<CUpti_ActivityMemset4*>(r);
        auto& a = copies["memset"];
        a.count++, a.ns += m->end - m->start, a.bytes += m->bytes;
        keep(m->start, m->end, 'm', std::to_string(m->bytes) + " B");
        break;
      }
      case CUPTI_ACTIVITY_KIND_SYNCHRONIZATION: {
        auto* s = reinterpret_cast<CUpti_ActivitySynchronization2*>(r);
        auto& a = syncs["sync type " + std::to_string(s->type)];
        a.count++, a.ns += s->end - s->start;
        keep(s->start, s->end, 's', "sync");
        break;
      }
      case CUPTI_ACTIVITY_KIND_RUNTIME: {
        auto* c = reinterpret_cast<CUpti_ActivityAPI*>(r);
        const char* name = nullptr;
        cuptiGetCallbackName(CUPTI_CB_DOMAIN_RUNTIME_API, c->cbid, &name);
        auto& a = apis[name ? name : "?"];
        a.count++, a.ns += c->end - c->start;
        keep(c->start, c->end, 'r', name ? name : "?");
        break;
      }
      default:
        break;
    }
  }
  std::free(b);
}
inline const CUpti_ActivityKind kinds[] = {
    CUPTI_ACTIVITY_KIND_CONCURRENT_KERNEL, CUPTI_ACTIVITY_KIND_MEMCPY, CUPTI_ACTIVITY_KIND_MEMSET,
    CUPTI_ACTIVITY_KIND_SYNCHRONIZATION, CUPTI_ACTIVITY_KIND_RUNTIME};
inline void init() {
  check(cuptiActivityRegisterCallbacks(buf_req, buf_done), "cuptiActivityRegisterCallbacks");
}
inline void on() {  // call with the stream idle
  for (auto k : kinds)
    check(cuptiActivityEnable(k), "cuptiActivityEnable");
  check(cuptiGetTimestamp(&t_on), "cuptiGetTimestamp");
}
inline void off() {
  uint64_t t = 0;
  check(cuptiGetTimestamp(&t), "cuptiGetTimestamp");
  for (auto k : kinds)
    check(cuptiActivityDisable(k), "cuptiActivityDisable");
  if (windows == 0) first_on = t_on, first_off = t;
  windows++, window_ns += t - t_on;
}
inline void dump(const char* path) {
  check(cuptiActivityFlushAll(1), "cuptiActivityFlushAll");
  size_t dropped = 0;
  check(cuptiActivityGetNumDroppedRecords(nullptr, 0, &dropped),
        "cuptiActivityGetNumDroppedRecords");
  FILE* f = std::fopen(path, "w");
  if (!f) {
    std::fprintf(stderr, "cupti_trace: cannot write %s\n", path);
    std::exit(1);
  }
  const double w = windows ? double(windows) : 1.0;
  std::fprintf(f, "windows %llu, mean window %.3f ms, dropped records %zu\n", windows,
               window_ns / w / 1e6, dropped);
  auto section = [&](const char* title, std::map<std::string, agg>& m) {
    std::vector<std::pair<std::string, agg>> v(m.begin(), m.end());
    std::sort(v.begin(), v.end(), [](auto& a, auto& b) { return a.second.ns > b.second.ns; });
    unsigned long long c = 0, ns = 0;
    for (auto& [n, a] : v)
      c += a.count, ns += a.ns;
    std::fprintf(f, "\n== %s: %.1f per window, %.3f ms per window\n", title, c / w, ns / w / 1e6);
    for (auto& [n, a] : v)
      std::fprintf(f, "%8.2f/w %9.4f ms/w %10.0f B/w  %s\n", a.count / w, a.ns / w / 1e6,
                   a.bytes / w, n.substr(0, 400).c_str());
  };
  section("kernels", kernels);
  section("copies", copies);
  section("syncs", syncs);
  section("runtime api", apis);
  // The first window in time order; GPU idle is the time between kernels, copies and memsets.
  std::sort(first_window.begin(), first_window.end(),
            [](const event& a, const event& b) { return a.start < b.start; });
  uint64_t busy_end = first_on, idle = 0;
  for (const auto& e : first_window)
    if (e.kind == 'k' || e.kind == 'c' || e.kind == 'm') {
      if (e.start > busy_end) idle += e.start - busy_end;
      busy_end = std::max(busy_end, e.end);
    }
  std::fprintf(
      f, "\n== timeline of the first window: %.3f ms, GPU idle %.3f ms before its last work\n",
      (first_off - first_on) / 1e6, idle / 1e6);
  for (const auto& e : first_window)
    if (e.kind != 'r' || e.name.find("GetLastError") == std::string::npos)
      std::fprintf(f, "%9.2f %8.2f %c %s\n", (e.start - first_on) / 1e3, (e.end - e.start) / 1e3,
                   e.kind, e.name.substr(0, 160).c_str());
  std::fclose(f);
}
}  // namespace trace

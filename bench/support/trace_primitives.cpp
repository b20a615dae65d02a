// What one call of each disc primitive costs the CPU on CUDA: kernel launches, copies, memsets,
// stream synchronisations and runtime API calls per call, from CUPTI (cupti_trace.hpp). The
// large-scene frame is bound by these fixed costs, so a primitive that synchronises or allocates
// more than its contract needs shows here. Built here, run on the GPU machine (libcupti.so on
// LD_LIBRARY_PATH there):
//
//   bash bench/support/trace_primitives.sh OUT_BINARY
//   OUT_BINARY [n]                       # n elements a call, default 300000
#include "support/cupti_trace.hpp"

#include <disc/core.hpp>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <utility>
#include <vector>

namespace {

struct is_even {
  DISC_HD bool operator()(std::uint32_t i) const { return i % 2 == 0; }
};
struct is_even_index {
  DISC_HD bool operator()(std::size_t i) const { return i % 2 == 0; }
};
struct write_index {
  disc::view<std::uint32_t> out;
  DISC_HD void operator()(std::size_t i) const { out[i] = static_cast<std::uint32_t>(i); }
};
struct halve {
  DISC_HD std::uint32_t operator()(std::uint32_t v) const { return v / 2; }
};
struct as_count {
  DISC_HD std::size_t operator()(std::size_t i) const { return i % 3; }
};

// The floor a launch through Thrust and CUB is compared with.
template <class F>
__global__ void direct_for_each(std::size_t n, F f) {
  const std::size_t i = std::size_t{blockIdx.x} * blockDim.x + threadIdx.x;
  if (i < n) f(i);
}

unsigned long long total(const std::map<std::string, trace::agg>& m) {
  unsigned long long c = 0;
  for (auto& [name, a] : m)
    c += a.count;
  return c;
}

// Runs `f` once untimed (first-call set-up), then `reps` times, each in a trace window that ends
// with one synchronisation of ours, and prints the counts per call.
template <class F>
void measure(const char* name, const disc::cuda& policy, F f, int reps = 20) {
  f();
  policy.synchronize();
  for (int r = 0; r < reps; ++r) {
    trace::on();
    f();
    policy.synchronize();
    trace::off();
  }
  trace::check(cuptiActivityFlushAll(1), "cuptiActivityFlushAll");
  const double w = reps;
  auto count = [&](std::map<std::string, trace::agg>& m, const std::string& key) {
    auto it = m.find(key);
    return it == m.end() ? 0.0 : double(it->second.count) / w;
  };
  std::printf("%-22s %7.2f %7.2f %7.2f %7.2f %7.2f %7.2f %7.2f %8.2f %9.1f\n", name,
              double(total(trace::kernels)) / w, count(trace::copies, "memcpy kind 2"),
              count(trace::copies, "memcpy kind 8") + count(trace::copies, "memcpy kind 1"),
              count(trace::copies, "memset"), double(total(trace::syncs)) / w - 1.0,
              count(trace::apis, "cudaMallocAsync_v11020"),
              count(trace::apis, "cudaGetLastError_v3020"), double(total(trace::apis)) / w - 1.0,
              double(trace::window_ns) / w / 1e3);
  std::vector<std::pair<unsigned long long, std::string>> slowest;
  for (auto& [api, a] : trace::apis)
    slowest.emplace_back(a.ns, api);
  std::sort(slowest.rbegin(), slowest.rend());
  for (std::size_t i = 0; i < slowest.size() && i < 3; ++i)
    std::printf("    %s %.1f us", slowest[i].second.c_str(), double(slowest[i].first) / w / 1e3);
  std::printf("\n");
  trace::kernels.clear(), trace::copies.clear(), trace::apis.clear(), trace::syncs.clear();
  trace::windows = 0, trace::window_ns = 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::size_t n = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 300'000;
  trace::init();
  const disc::cuda p;
  using dm = disc::device_memory;
  disc::buffer<std::uint32_t, dm> a(p, n), b(p, n), c(p, n), d(p, n);
  disc::buffer<std::uint64_t, dm> k64(p, n);
  disc::buffer<std::uint32_t, dm> count(p, 1);
  disc::sequence(p, a);
  std::printf("n = %zu; per call (our own synchronisation and its API call not counted)\n", n);
  std::printf("%-22s %7s %7s %7s %7s %7s %7s %7s %8s %9s\n", "call", "kernels", "D2H", "D2D",
              "memset", "syncs", "malloc", "getLErr", "api", "us");
  measure("for_each_index", p, [&] { disc::for_each_index(p, n, write_index{b.view()}); });
  measure("direct <<<>>>", p, [&] {
    direct_for_each<<<static_cast<unsigned>((n + 255) / 256), 256, 0, p.stream()>>>(
        n, write_index{b.view()});
  });
  measure("fill", p, [&] { disc::fill(p, b, 7u); });
  measure("sequence", p, [&] { disc::sequence(p, b); });
  measure("copy", p, [&] { disc::copy(p, a, b); });
  measure("copy_any", p, [&] { disc::copy_any(p, a.view(), b.view()); });
  measure("transform", p, [&] { disc::transform(p, a, b, halve{}); });
  measure("gather", p, [&] { disc::gather(p, a, a, b); });
  measure("exclusive_scan", p, [&] { disc::exclusive_scan(p, a, b, 0u); });
  measure("inclusive_scan", p, [&] { disc::inclusive_scan(p, a, b); });
  measure("lower_bound", p, [&] { disc::lower_bound(p, a, b, c); });
  measure("sort u32", p, [&] {
    disc::copy(p, a, b);
    disc::sort(p, b);
  });
  measure("sort_by_key u64", p, [&] {
    disc::fill(p, k64, std::uint64_t{5});
    disc::sort_by_key(p, k64, b);
  });
  measure("reduce", p, [&] { (void)disc::reduce(p, a, 0u); });
  measure("transform_reduce", p,
          [&] { (void)disc::transform_reduce(p, n, as_count{}, std::size_t{0}); });
  measure("count_if", p, [&] { (void)disc::count_if(p, a, is_even{}); });
  measure("copy_if", p, [&] { (void)disc::copy_if(p, a, b, is_even{}); });
  measure("select_indices", p, [&] { (void)disc::select_indices(p, n, b, is_even_index{}); });
  measure("unique", p, [&] {
    disc::transform(p, a, b, halve{});
    (void)disc::unique(p, b);
  });
  measure("reduce_by_key", p, [&] {
    disc::transform(p, a, c, halve{});
    (void)disc::reduce_by_key(p, c, a, b, d);
  });
  measure("to_host (1 value)", p, [&] { (void)disc::to_host(p, count); });
  measure("buffer alloc+free", p, [&] { disc::buffer<std::uint32_t, dm> t(p, n); });
  return 0;
}

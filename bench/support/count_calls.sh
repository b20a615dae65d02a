#!/usr/bin/env bash
# Counts, per stage of mapper::integrate, the bulk calls disc makes on frames [COUNT_FROM,
# COUNT_TO) (default 300-500) of disc_large_scene, on the CPU: no GPU needed. The CUDA backend
# runs the same calls (one source), so this is its census too: every call that hands a value back
# to the host (a count, a size, to_host) is a stream synchronisation there, copy_any is a
# cudaMemcpyAsync, and every other call is one or more kernel launches. It builds a host
# disc_large_scene against a scratch copy of include/ with a counter in detail::with_thrust,
# copy_any and to_host; the stage is the index of
# stage_clock::lap (-1 input checks, 0 front end, 1 features, 2 broad phase, 3 overlap, 4 update).
#
#   bash bench/support/count_calls.sh OUT_BINARY          # g++, about 1 min
#   COUNT_FROM=300 COUNT_TO=500 OUT_BINARY --backend host --frames 500 --coverage-stride 16
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
out=${1:?usage: count_calls.sh OUT_BINARY}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp -r "$root/include" "$work/include"
python3 - "$root" "$work" <<'PY'
import sys
root, work = sys.argv[1], sys.argv[2]
def patch(path, pairs, dst=None):
    s = open(path).read()
    for old, new in pairs:
        assert old in s, f"{path} changed: update count_calls.sh ({old[:40]!r})"
        s = s.replace(old, new, 1)
    open(dst or path, "w").write(s)
inc = work + "/include/disc/"
patch(inc + "core/detail/thrust_policy.hpp", [
    ("#pragma once", "#pragma once\n#include <map>\n#include <string>\n#include <type_traits>"),
    ("template <class F>\ndecltype(auto) with_thrust(const host& policy, std::string_view where, F&& f) {\n",
     """struct call_counter {
  static inline bool on = false;
  static inline int stage = 0;
  static inline std::map<std::string, std::pair<long, long>> calls;  // -> (async, value)
  static void add(std::string_view where, bool value) {
    if (!on) return;
    auto& c = calls[std::to_string(stage) + " " + std::string(where)];
    ++(value ? c.second : c.first);
  }
};
template <class F>
decltype(auto) with_thrust(const host& policy, std::string_view where, F&& f) {
  call_counter::add(where, !std::is_void_v<decltype(f(thrust::omp::par))>);
""")])
# A copy_any is a cudaMemcpyAsync on CUDA, not a kernel: count it as itself, not as the host
# backend's disc::copy inside it.
patch(inc + "core/copy.hpp", [
    ("#pragma once", "#pragma once\n#include <utility>"),
    ("  } else {\n    copy(policy, src, dst);\n",
     "  } else {\n    detail::call_counter::add(\"copy_any (cudaMemcpyAsync)\", false);\n"
     "    const bool was_on = std::exchange(detail::call_counter::on, false);\n"
     "    copy(policy, src, dst);\n    detail::call_counter::on = was_on;\n"),
    ("  std::vector<T> out(src.size());\n",
     "  detail::call_counter::add(\"to_host\", true);\n"
     "  std::vector<T> out(src.size());\n"),
    ("  static_assert((std::is_trivially_copyable_v<T> && ...));\n",
     "  static_assert((std::is_trivially_copyable_v<T> && ...));\n"
     "  detail::call_counter::add(\"read_each\", true);\n")])
# The host runs a known-count selection and one whose count goes to device memory as the counting
# one, and a reduction into device memory as one that returns its value; on CUDA none of them
# reads anything back.
patch(inc + "core/detail/value_calls.hpp", [
    ("                        Out out, Pred pred) {\n  static_cast<void>(select_range(",
     "                        Out out, Pred pred) {\n  call_counter::add(\"select_indices_known\", false);\n"
     "  const bool was_on = std::exchange(call_counter::on, false);\n"
     "  struct restore { bool v; ~restore() { call_counter::on = v; } } r{was_on};\n"
     "  static_cast<void>(select_range("),
    ("                       Op op, T* result) {\n  *result = reduce_range(",
     "                       Op op, T* result) {\n  call_counter::add(\"reduce_range_into\", false);\n"
     "  const bool was_on = std::exchange(call_counter::on, false);\n"
     "  struct restore { bool v; ~restore() { call_counter::on = v; } } r{was_on};\n"
     "  *result = reduce_range("),
    ("                       Pred pred, std::int64_t* count) {\n  *count = ",
     "                       Pred pred, std::int64_t* count) {\n"
     "  call_counter::add(\"select_indices_into\", false);\n"
     "  const bool was_on = std::exchange(call_counter::on, false);\n"
     "  struct restore { bool v; ~restore() { call_counter::on = v; } } r{was_on};\n"
     "  *count = ")])
# for_each_indices is one launch on CUDA however many loops it runs; the host runs them in turn.
patch(inc + "core/fused.hpp", [
    ("void launch_fused(const host& policy, const index_loop<F>&... loops) {\n",
     "void launch_fused(const host& policy, const index_loop<F>&... loops) {\n"
     "  call_counter::add(\"disc::for_each_indices\", false);\n"
     "  const bool was_on = std::exchange(call_counter::on, false);\n"
     "  struct restore { bool v; ~restore() { call_counter::on = v; } } r{was_on};\n")])
patch(inc + "map/mapper.hpp", [
    ("    auto checks = detail::validate_frame(policy_, frame, map_, where);",
     "    detail::call_counter::stage = -1;\n    auto checks = detail::validate_frame(policy_, frame, map_, where);"),
    ("    stage_clock clock(policy_, config_.time_stages);",
     "    detail::call_counter::stage = 0;\n    stage_clock clock(policy_, config_.time_stages);"),
    ("    double lap() {\n", "    double lap() {\n      ++detail::call_counter::stage;\n")])
patch(root + "/bench/large_scene/main.cpp", [
    ("      const disc::frame_stats st = mapper.integrate(in);",
     """      const auto env = [](const char* k, long d) { return std::getenv(k) ? std::atol(std::getenv(k)) : d; };
      disc::detail::call_counter::on = long(f) >= env("COUNT_FROM", 300) && long(f) < env("COUNT_TO", 500);
      const disc::frame_stats st = mapper.integrate(in);
      disc::detail::call_counter::on = false;"""),
    ("  const auto rows = map_frames(policy, o, src, traj, mapper);",
     """  const auto rows = map_frames(policy, o, src, traj, mapper);
  {
    using cc = disc::detail::call_counter;
    const double w = std::getenv("COUNT_TO") ? std::atof(std::getenv("COUNT_TO")) - std::atof(std::getenv("COUNT_FROM") ? std::getenv("COUNT_FROM") : "300") : 200.0;
    double a = 0, v = 0;
    std::printf("calls per integrate (stage: -1 input checks, 0 front end, 1 features, 2 broad phase, 3 overlap, 4 update)\\n%8s %8s  stage call\\n", "async", "value");
    for (const auto& [k, c] : cc::calls) { std::printf("%8.2f %8.2f  %s\\n", c.first / w, c.second / w, k.c_str()); a += c.first; v += c.second; }
    std::printf("total: %.1f async calls (kernel launches or copies on CUDA), %.1f value-returning (stream synchronisations on CUDA)\\n", a / w, v / w);
  }""")], work + "/main.cpp")
PY
g++ -std=c++20 -O3 -DNDEBUG -fopenmp -I"$work/include" -I"$root/bench" -I"$root/examples" \
  -isystem /usr/local/cuda/include/cccl -isystem /usr/include/eigen3 -o "$out" "$work/main.cpp"
echo "built $out"

#!/usr/bin/env bash
# Builds trace_large_scene: disc_large_scene with bench/support/cupti_trace.hpp around every
# integrate of frames [TRACE_FROM, TRACE_TO) (default 100-200), which writes TRACE_OUT
# (default trace.txt) at the end: kernels, copies, syncs and runtime API calls per integrate.
#
#   bash bench/support/trace_large_scene.sh OUT_BINARY      # nvcc 13 with CUPTI, about 6 min
#   TRACE_FROM=300 TRACE_TO=500 TRACE_OUT=t.txt OUT_BINARY --backend cuda --frames 500
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
out=${1:?usage: trace_large_scene.sh OUT_BINARY}
cuda=${CUDA_HOME:-/usr/local/cuda}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
python3 - "$root/bench/large_scene/main.cpp" "$work/main.cu" <<'PY'
import sys
s = open(sys.argv[1]).read()
def sub(old, new):
    global s
    assert old in s, "bench/large_scene/main.cpp changed: update trace_large_scene.sh"
    s = s.replace(old, new, 1)
sub('#include <disc/core.hpp>', '#include "support/cupti_trace.hpp"\n#include <disc/core.hpp>')
sub('''      const disc::frame_stats st = mapper.integrate(in);
      policy.synchronize();''', '''      const auto env = [](const char* k, long d) { return std::getenv(k) ? std::atol(std::getenv(k)) : d; };
      const bool traced = long(f) >= env("TRACE_FROM", 100) && long(f) < env("TRACE_TO", 200);
      if (traced) trace::on();
      const disc::frame_stats st = mapper.integrate(in);
      policy.synchronize();
      if (traced) trace::off();''')
sub('  const auto rows = map_frames(policy, o, src, traj, mapper);', '''  trace::init();
  const auto rows = map_frames(policy, o, src, traj, mapper);
  trace::dump(std::getenv("TRACE_OUT") ? std::getenv("TRACE_OUT") : "trace.txt");''')
open(sys.argv[2], "w").write(s)
PY
"$cuda/bin/nvcc" -std=c++20 -O3 -DNDEBUG -arch=sm_90 --extended-lambda --expt-relaxed-constexpr \
  --diag-suppress=20011,20012,20013,20014,20015 -Xcompiler=-fopenmp -I"$root/include" \
  -I"$root/bench" -I"$root/examples" -isystem /usr/include/eigen3 -o "$out" "$work/main.cu" \
  -L"$cuda/lib64" -L"$cuda/lib" -lcupti -lcublas
echo "built $out (needs libcupti.so on LD_LIBRARY_PATH where it runs)"

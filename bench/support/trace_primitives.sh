#!/usr/bin/env bash
# Builds trace_primitives (bench/support/trace_primitives.cpp): runtime calls, copies and
# synchronisations per call of each disc primitive on CUDA. nvcc 13 with CUPTI, under a minute.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
out=${1:?usage: trace_primitives.sh OUT_BINARY}
cuda=${CUDA_HOME:-/usr/local/cuda}
"$cuda/bin/nvcc" -x cu -std=c++20 -O3 -DNDEBUG -arch=sm_90 --extended-lambda \
  --expt-relaxed-constexpr --diag-suppress=20011,20012,20013,20014,20015 -Xcompiler=-fopenmp \
  -Xcompiler=-Wall,-Wextra,-Werror -I"$root/include" -I"$root/bench" -o "$out" \
  "$root/bench/support/trace_primitives.cpp" -L"$cuda/lib64" -L"$cuda/lib" -lcupti
echo "built $out (needs libcupti.so on LD_LIBRARY_PATH where it runs)"

#!/usr/bin/env bash
# Sets up, builds and runs disc's main job. Until the end-to-end mapping demo exists, this runs
# the most complete program there is: the core benchmarks at 1e6 keys on the host backend.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
build=${DISC_BUILD_DIR:-build}
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DDISC_ENABLE_CUDA=OFF >/dev/null
cmake --build "$build" -j"$(nproc)" --target disc_bench
"$build/bench/disc_bench" --benchmark_filter='/1000000/'

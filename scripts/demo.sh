#!/usr/bin/env bash
# Sets up, builds and runs disc's main job: disc_demo, the whole DISC pipeline on a seeded
# synthetic building (render, simulated segmenter and CLIP-/DINO-like models, disc::mapper,
# finalize, quality against the ground truth). On CUDA when a GPU and nvcc are present, else on
# the host backend (1000 frames at stride 2, about 8 minutes on 2 cores). Extra arguments go to
# disc_demo (docs/demo.md), e.g. `bash scripts/demo.sh --frames 200 --output out`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
build=${DISC_BUILD_DIR:-build}
cuda=OFF
if command -v nvidia-smi >/dev/null 2>&1 && nvidia-smi -L >/dev/null 2>&1 &&
   { command -v nvcc >/dev/null 2>&1 || [ -x /usr/local/cuda/bin/nvcc ]; }; then
  export PATH=/usr/local/cuda/bin:$PATH
  cuda=ON build=${DISC_BUILD_DIR:-build-cuda}
fi
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DDISC_ENABLE_CUDA=$cuda >/dev/null
cmake --build "$build" -j"$(nproc)" --target disc_demo
"$build/examples/disc_demo" "$@"

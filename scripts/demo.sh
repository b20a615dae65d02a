#!/usr/bin/env bash
# Sets up, builds and runs disc's main job. Until the end-to-end mapping demo exists, this is the
# most complete program there is: disc_voxelize on a real Replica frame (1200x680 depth,
# back-projected with its pose, 816 k points) at 2.5 cm, on CUDA when a GPU and nvcc are present,
# else on the host backend. The voxel centroids are written to build/replica_frame0_voxels.ply.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
data=../shared/data/replica_room0
backend=host
build=${DISC_BUILD_DIR:-build}
cuda=OFF
if command -v nvidia-smi >/dev/null 2>&1 && nvidia-smi -L >/dev/null 2>&1 &&
   { command -v nvcc >/dev/null 2>&1 || [ -x /usr/local/cuda/bin/nvcc ]; }; then
  export PATH=/usr/local/cuda/bin:$PATH
  backend=cuda cuda=ON build=${DISC_BUILD_DIR:-build-cuda}
fi
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DDISC_ENABLE_CUDA=$cuda >/dev/null
cmake --build "$build" -j"$(nproc)" --target disc_voxelize
"$build/examples/disc_voxelize" "$data/results/depth000000.png" \
  --intrinsics 600,600,599.5,339.5 --depth-scale 6553.5 \
  --pose-file "$data/traj.txt" --pose-index 0 \
  --voxel-size 0.025 --backend "$backend" --output "$build/replica_frame0_voxels.ply"

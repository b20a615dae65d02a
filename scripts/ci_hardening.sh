#!/usr/bin/env bash
# CI's hardening step (issue 10): the host tests of the input-facing and core modules under
# AddressSanitizer + UndefinedBehaviorSanitizer, then every reader's libFuzzer target for a
# bounded time from its seed corpus, frame ingestion (`integrate`) included. The mapper and
# simulator modules' tests (map, sim) take most of an hour on two cores under sanitizers; they
# run with scripts/sanitize.sh outside CI (docs/reliability.md has their results).
#
#   bash scripts/ci_hardening.sh [FUZZ_SECONDS]   default 30 s per fuzz target
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-30}
if ! command -v clang++ >/dev/null 2>&1; then
  sudo_cmd=""
  [ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq clang
fi
start=$(date +%s)
bash scripts/sanitize.sh core hash voxel io spatial geometry cluster features eval
echo "ci_hardening: sanitizer tests took $(( $(date +%s) - start )) s"
start=$(date +%s)
bash scripts/fuzz.sh "$seconds" ply xyz npy map_file dataset inference integrate
echo "ci_hardening: fuzzing took $(( $(date +%s) - start )) s"

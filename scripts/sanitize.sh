#!/usr/bin/env bash
# Builds the host tests under sanitizers and runs them with ctest (docs/reliability.md has the
# results and times).
#
#   bash scripts/sanitize.sh [MODULE...]         AddressSanitizer + UndefinedBehaviorSanitizer
#                                                (g++, build-asan/), every module by default
#   bash scripts/sanitize.sh --tsan [MODULE...]  ThreadSanitizer (clang++ with LLVM's libomp and
#                                                its Archer tool, build-tsan/), default: cluster
#
# Modules: core hash voxel io spatial geometry cluster features map eval sim. Every sanitizer
# report is fatal (-fno-sanitize-recover=all), except UBSan's `null` and `nonnull-attribute`
# checks, left recoverable only so that tests/support/ubsan.supp can silence the known reports it
# lists (halt_on_error=1 still stops at any other). Environment: DISC_SANITIZE_JOBS=n (build jobs,
# default nproc), DISC_SANITIZE_BUILD=dir.
set -euo pipefail
cd "$(dirname "$0")/.."
all="core hash voxel io spatial geometry cluster features map eval sim"
mode=asan
if [ "${1:-}" = "--tsan" ]; then
  mode=tsan
  shift
fi
jobs=${DISC_SANITIZE_JOBS:-$(nproc)}
supp="$PWD/tests/support/ubsan.supp"
common=(-G Ninja -DCMAKE_BUILD_TYPE= -DDISC_ENABLE_CUDA=OFF -DDISC_BUILD_TESTS=ON
        -DDISC_BUILD_BENCH=OFF -DDISC_BUILD_EXAMPLES=OFF -DDISC_BUILD_FUZZERS=OFF)
if [ "$mode" = asan ]; then
  modules=${*:-$all}
  build=${DISC_SANITIZE_BUILD:-build-asan}
  flags="-O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all"
  flags="$flags -fsanitize-recover=null,nonnull-attribute"
  [ -f "$build/CMakeCache.txt" ] || cmake -S . -B "$build" "${common[@]}" \
    -DCMAKE_CXX_COMPILER=g++ -DCMAKE_CXX_FLAGS="$flags" \
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined"
  export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:strict_string_checks=1:check_initialization_order=1}
  export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1:suppressions=$supp}
else
  modules=${*:-cluster}
  build=${DISC_SANITIZE_BUILD:-build-tsan}
  command -v clang++ >/dev/null || { echo "sanitize.sh: --tsan needs clang++"; exit 2; }
  # Archer (LLVM's OpenMP tool for TSan) tells TSan about OpenMP's barriers, tasks and locks; with
  # libgomp, which TSan cannot see into, every parallel region reports false races.
  archer=$(clang++ -print-file-name=libarcher.so)
  [ -f "$archer" ] || archer=$(ls /usr/lib/llvm-*/lib/libarcher.so 2>/dev/null | head -1)
  [ -f "$archer" ] || { echo "sanitize.sh: libarcher.so not found (Debian: libomp-dev)"; exit 2; }
  [ -f "$build/CMakeCache.txt" ] || cmake -S . -B "$build" "${common[@]}" \
    -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_CXX_FLAGS="-O1 -g -fsanitize=thread" \
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=thread"
  export OMP_TOOL_LIBRARIES=$archer
  export TSAN_OPTIONS=${TSAN_OPTIONS:-ignore_noninstrumented_modules=1:halt_on_error=1:second_deadlock_stack=1}
  export ARCHER_OPTIONS=${ARCHER_OPTIONS:-verbose=1}
fi
targets=""
regex=""
for m in $modules; do
  targets="$targets disc_test_$m"
  regex="$regex|$m"
done
start=$(date +%s)
# shellcheck disable=SC2086
cmake --build "$build" -j"$jobs" --target $targets
built=$(date +%s)
ctest --test-dir "$build" --output-on-failure -j"$jobs" -R "^(${regex#|})\$"
end=$(date +%s)
echo "sanitize.sh ($mode): $modules: build $((built - start)) s, tests $((end - built)) s"

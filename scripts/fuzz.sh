#!/usr/bin/env bash
# Builds disc's libFuzzer targets (clang, ASan + UBSan, build-fuzz/) and runs each for the given
# seconds (default 60) from its seed corpus in tests/fuzz/corpus/<target>. Exits non-zero when
# any target found a crash, a sanitizer report, a timeout or an out-of-memory input; the inputs
# are kept in build-fuzz/artifacts/<target>/ (replay one: build-fuzz/tests/fuzz/disc_fuzz_<target>
# FILE). docs/reliability.md has the results.
#
#   bash scripts/fuzz.sh [SECONDS] [TARGET...]   fuzz all targets, or the ones named
#   bash scripts/fuzz.sh --make-corpus           rewrite the hand-made seeds in tests/fuzz/corpus
# Environment: DISC_FUZZ_BUILD=dir (build-fuzz), DISC_FUZZ_JOBS=n (build jobs, nproc),
# DISC_FUZZ_ARGS="..." (more libFuzzer flags).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${DISC_FUZZ_BUILD:-build-fuzz}
all="ply xyz npy map_file dataset inference integrate"
make_corpus=0
seconds=60
if [ "${1:-}" = "--make-corpus" ]; then
  make_corpus=1
  shift
elif [ $# -gt 0 ] && [[ "$1" =~ ^[0-9]+$ ]]; then
  seconds=$1
  shift
fi
targets=${*:-$all}
command -v clang++ >/dev/null || { echo "fuzz.sh: clang++ is needed (apt-get install clang)"; exit 2; }

if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S . -B "$build" -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE= \
        -DCMAKE_CXX_FLAGS="-O1 -g" -DDISC_ENABLE_CUDA=OFF -DDISC_BUILD_FUZZERS=ON \
        -DDISC_BUILD_TESTS=OFF -DDISC_BUILD_BENCH=OFF -DDISC_BUILD_EXAMPLES=OFF
fi
# Scratch files of the targets go to memory where possible.
if [ -d /dev/shm ] && [ -w /dev/shm ]; then export TMPDIR=/dev/shm; fi
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1:suppressions=$PWD/tests/support/ubsan.supp}

if [ "$make_corpus" = 1 ]; then
  cmake --build "$build" -j"${DISC_FUZZ_JOBS:-$(nproc)}" --target disc_fuzz_make_corpus
  "$build/tests/fuzz/disc_fuzz_make_corpus" tests/fuzz/corpus
  exit 0
fi

cmake --build "$build" -j"${DISC_FUZZ_JOBS:-$(nproc)}" \
      --target $(for t in $targets; do printf 'disc_fuzz_%s ' "$t"; done)
failed=""
for t in $targets; do
  work="$build/corpus/$t"        # what this run adds; the repo's seeds stay as they are
  artifacts="$build/artifacts/$t"
  mkdir -p "$work" "$artifacts" "tests/fuzz/corpus/$t"
  echo "== fuzz $t for ${seconds}s"
  start=$(date +%s)
  # shellcheck disable=SC2086
  if "$build/tests/fuzz/disc_fuzz_$t" -max_total_time="$seconds" -timeout=30 -rss_limit_mb=4096 \
       -max_len=65536 -dict=tests/fuzz/disc.dict -artifact_prefix="$artifacts/" \
       -print_final_stats=1 ${DISC_FUZZ_ARGS:-} "$work" "tests/fuzz/corpus/$t" \
       >"$build/fuzz_$t.log" 2>&1; then
    echo "   ok: $(grep -o 'Done [0-9]* runs' "$build/fuzz_$t.log" | tail -1)" \
         "in $(( $(date +%s) - start )) s, corpus $(ls "$work" | wc -l) files"
  else
    echo "   FAILED (log: $build/fuzz_$t.log, inputs: $artifacts/)"
    grep -E 'ERROR|runtime error|disc fuzz finding|deadly signal' "$build/fuzz_$t.log" | head -5 || true
    failed="$failed $t"
  fi
done
if [ -n "$failed" ]; then
  echo "fuzz.sh: findings in:$failed"
  exit 1
fi
echo "fuzz.sh: no findings in $targets (${seconds}s each)"

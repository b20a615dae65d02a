#!/usr/bin/env bash
# Runs the CUDA test binaries' GPU cases under compute-sanitizer, one process per test case, so a
# slow binary (map_cuda under racecheck takes longer than one device call) can be spread over
# several calls and every case still gets its own error summary.
#
#   tests/support/compute_sanitizer.sh BUILD_DIR TOOL [MODULE...] [-- CASE_FILTER]
#
# TOOL is memcheck, racecheck, synccheck or initcheck; MODULEs default to every *_cuda binary in
# BUILD_DIR/tests. The cases run are those whose name or tag says cuda (Catch2 spec
# "*cuda*,[cuda]"), or CASE_FILTER. Environment: JOBS (parallel processes, default 2: more
# processes than that slow each other down past their limits), CASE_TIMEOUT (seconds per case,
# default 300), LOG_DIR (default BUILD_DIR/sanitizer-TOOL), SKIP_DONE=1 to skip the cases an
# earlier run found clean (resuming on a warm machine; failed cases run again).
# Prints one line per case and a total; exits non-zero when any case failed, timed out or
# reported an error.
set -u -o pipefail
[ $# -ge 2 ] || { sed -n 2,15p "$0"; exit 2; }
build=$1 tool=$2
shift 2
modules=() filter='*cuda*,[cuda]'
while [ $# -gt 0 ]; do
  if [ "$1" = "--" ]; then filter=$2; break; fi
  modules+=("$1"); shift
done
if [ ${#modules[@]} -eq 0 ]; then
  for b in "$build"/tests/disc_test_*_cuda; do
    m=${b##*/disc_test_}; modules+=("${m%_cuda}")
  done
fi
export tool CASE_TIMEOUT=${CASE_TIMEOUT:-300} SKIP_DONE=${SKIP_DONE:-0}
export LOG_DIR=${LOG_DIR:-$build/sanitizer-$tool}
mkdir -p "$LOG_DIR"

# Catch2 test specs treat , [ ] " and \ specially: escape them so each name matches only itself.
run_case() {
  local bin=$1 name=$2 module=$3
  local log="$LOG_DIR/$module-$(printf '%s' "$name" | md5sum | cut -c1-12).log"
  if [ "$SKIP_DONE" = 1 ] && [ -e "$log.clean" ]; then
    printf 'skip  %s: %s\n' "$module" "$name"; return 0
  fi
  local spec
  spec=$(printf '%s' "$name" | sed -e 's/[][\\,"]/\\&/g')
  timeout "$CASE_TIMEOUT" compute-sanitizer --tool "$tool" --error-exitcode 99 "$bin" "$spec" \
    > "$log" 2>&1
  local rc=$? verdict=ok
  rm -f "$log.clean"
  case $rc in
    0) grep -q 'SUMMARY: 0 ' "$log" || verdict=nosummary ;;
    99) verdict=ERRORS ;;
    124 | 137) verdict=TIMEOUT ;;
    *) verdict=FAILED ;;
  esac
  # A case that throws before its first CUDA call (a failing memory resource, a null argument)
  # passes, but compute-sanitizer exits non-zero because it had nothing to instrument.
  if [ $verdict = FAILED ] && grep -q 'terminated before first instrumented API call' "$log" &&
    grep -q '^All tests passed' "$log"; then
    verdict=ok
  fi
  grep -q 'No test cases matched' "$log" && verdict=NOMATCH
  printf '%-9s %s: %s (%s)\n' "$verdict" "$module" "$name" \
    "$(grep -o '[A-Z]* SUMMARY: .*' "$log" | tail -1)"
  [ "$verdict" = ok ] && touch "$log.clean"
}
export -f run_case

status=0
for m in "${modules[@]}"; do
  bin="$build/tests/disc_test_${m}_cuda"
  [ -x "$bin" ] || { echo "missing $bin"; status=1; continue; }
  # Catch2 v2 exits with the number of cases it listed.
  { "$bin" --list-test-names-only "$filter" || true; } | sed -e '/^$/d' -e '/test cases/d' |
    tr '\n' '\0' | xargs -0 -P "${JOBS:-2}" -I{} bash -c 'run_case "$0" "$1" "$2"' "$bin" {} "$m" ||
    status=1
done
echo "compute-sanitizer $tool: $([ $status = 0 ] && echo clean || echo 'see the lines above'); logs in $LOG_DIR"
exit $status

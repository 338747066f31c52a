#!/usr/bin/env bash
# A fuzzing campaign over every target of tests/fuzz, starting from the kept corpus.
#
#   scripts/fuzz.sh [--minutes N] [--jobs J]
#
# N minutes of wall-clock time in total (default 10), shared evenly by the targets, J of them
# running at a time (default 1; the machine has 2 cores). New inputs go to
# build-fuzz/campaign/<target>/ (the kept corpus is only read); crashes, timeouts (-timeout=10 s)
# and out-of-memory inputs (-rss_limit_mb=2048) are saved as build-fuzz/campaign/<target>-*.
# Exits non-zero when any target found something. To keep new inputs, minimize into the corpus:
#   build-fuzz/tests/fuzz/<target>_fuzzer -merge=1 tests/fuzz/corpus/<target> build-fuzz/campaign/<target>
set -euo pipefail
cd "$(dirname "$0")/.."

minutes=10
jobs=1
while [ $# -gt 0 ]; do
  case "$1" in
    --minutes) minutes=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    *) echo "usage: $0 [--minutes N] [--jobs J]" >&2; exit 2 ;;
  esac
done

scripts/fuzz-build.sh
FUZZ_BUILD_DIR=${FUZZ_BUILD_DIR:-build-fuzz}
targets=()
for exe in "$FUZZ_BUILD_DIR"/tests/fuzz/*_fuzzer; do targets+=("$(basename "$exe" _fuzzer)"); done
# Wall time split so that J targets at a time finish within N minutes.
seconds=$(( minutes * 60 * jobs / ${#targets[@]} ))
out="$FUZZ_BUILD_DIR/campaign"
mkdir -p "$out"
echo "fuzz: ${#targets[@]} targets, ${seconds} s each, ${jobs} at a time; logs in $out/"

run_one() {
  local target=$1 dict=()
  case "$target" in mesh_obj|mesh_off|mesh_ply|mesh_stl) dict=(-dict="tests/fuzz/${target#mesh_}.dict") ;; esac
  mkdir -p "$out/$target"
  "$FUZZ_BUILD_DIR/tests/fuzz/${target}_fuzzer" -max_total_time="$seconds" -timeout=10 \
    -rss_limit_mb=2048 -print_final_stats=1 "${dict[@]}" -artifact_prefix="$out/$target-" \
    "$out/$target" "tests/fuzz/corpus/$target" >"$out/$target.log" 2>&1
}

status=0
running=0
pids=()
names=()
for target in "${targets[@]}"; do
  run_one "$target" &
  pids+=($!)
  names+=("$target")
  running=$((running + 1))
  if [ "$running" -ge "$jobs" ]; then
    wait -n || true
    running=$((running - 1))
  fi
done
for i in "${!pids[@]}"; do wait "${pids[$i]}" 2>/dev/null || true; done

printf '%-18s %12s %10s %8s %s\n' target executions exec/s corpus result
for target in "${targets[@]}"; do
  log="$out/$target.log"
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  files=$(find "$out/$target" "tests/fuzz/corpus/$target" -type f | wc -l)
  result=ok
  if compgen -G "$out/$target-*" >/dev/null; then
    result="FOUND: $(echo "$out/$target"-*)"
    status=1
  elif ! grep -q '^Done ' "$log"; then
    result="did not finish (see $log)"
    status=1
  fi
  printf '%-18s %12s %10s %8s %s\n' "$target" "${execs:-?}" "${rate:-?}" "$files" "$result"
done
exit $status

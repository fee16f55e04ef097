#!/usr/bin/env bash
# Builds the fuzz targets (tests/fuzz, libFuzzer) with clang under AddressSanitizer and
# UndefinedBehaviorSanitizer into build-fuzz/ (or $THEAD_FUZZ_BUILD_DIR) and runs them, each on
# its seeds (tests/fuzz/corpus/NAME) and the corpus it grew before (build-fuzz/corpus/NAME).
#
#   scripts/fuzz.sh [TARGET ...] [--seconds N] [--runs N] [--build-only] [--list]
#
# TARGET: names as in tests/fuzz/CMakeLists.txt (labels, markup, ...); none: all of them.
# Dictionaries: tests/fuzz/NAME.dict, else json.dict for the targets whose seeds are JSON.
# --seconds N: how long each target runs (default 25). A crash, leak, timeout (10 s an input) or
# out-of-memory (2 GB) stops that target and leaves its input in build-fuzz/findings/NAME/;
# the script prints a table (executions, coverage, findings) and fails when any target found one.
# --runs N: each target stops after N executions (default: none), or at --seconds if sooner; the
# long runs of docs/reliability.md are --runs 10000000 --seconds 5400.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${THEAD_FUZZ_BUILD_DIR:-$root/build-fuzz}"
seconds=25
runs=-1
build_only=0
list=0
targets=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --seconds) seconds="$2"; shift 2 ;;
    --runs) runs="$2"; shift 2 ;;
    --build-only) build_only=1; shift ;;
    --list) list=1; shift ;;
    -h|--help) sed -n '2,14p' "$0"; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) targets+=("$1"); shift ;;
  esac
done
all=($(sed -n 's/^thead_fuzz_target(\([a-z_]*\) .*/\1/p' "$root/tests/fuzz/CMakeLists.txt"))
if [[ $list -eq 1 ]]; then printf '%s\n' "${all[@]}"; exit 0; fi
[[ ${#targets[@]} -eq 0 ]] && targets=("${all[@]}")
for t in "${targets[@]}"; do
  [[ " ${all[*]} " == *" $t "* ]] || { echo "fuzz.sh: no target \"$t\" (they are: ${all[*]})" >&2; exit 2; }
done

export CCACHE_BASEDIR="$root" CCACHE_NOHASHDIR=1
CC=clang CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DTHEAD_BUILD_FUZZ=ON -DTHEAD_BUILD_TESTS=OFF -DTHEAD_BUILD_BENCH=OFF -DTHEAD_BUILD_GUI=OFF >/dev/null
cmake --build "$build" -j "${THEAD_JOBS:-$(nproc)}" --target $(printf 'fuzz_%s ' "${targets[@]}")
[[ $build_only -eq 1 ]] && exit 0

# Scratch files (the readers that take a path, the catalog's model copies) in memory where there
# is a tmpfs: the catalog target writes a model per input.
scratch="${TMPDIR:-/tmp}"
[[ -z "${TMPDIR:-}" && -d /dev/shm && -w /dev/shm ]] && scratch=/dev/shm
export ASAN_OPTIONS="detect_leaks=1:allocator_may_return_null=1:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="print_stacktrace=1:${UBSAN_OPTIONS:-}"
found=0
summary=()
for t in "${targets[@]}"; do
  corpus="$build/corpus/$t" findings="$build/findings/$t/" log="$build/logs/$t.log"
  mkdir -p "$corpus" "$findings" "$(dirname "$log")"
  # The target's dictionary: NAME.dict, else json.dict for a target whose seeds are JSON.
  dict=()
  if [[ -f "$root/tests/fuzz/$t.dict" ]]; then
    dict=(-dict="$root/tests/fuzz/$t.dict")
  elif head -c1 "$(ls "$root/tests/fuzz/corpus/$t"/* | head -1)" | grep -q '{'; then
    dict=(-dict="$root/tests/fuzz/json.dict")
  fi
  status=0
  TMPDIR="$scratch" "$build/bin/fuzz_$t" "${dict[@]}" -max_total_time="$seconds" -runs="$runs" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$findings" "$corpus" "$root/tests/fuzz/corpus/$t" >"$log" 2>&1 || status=$?
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1 || true)
  cov=$( (grep -a -o 'cov: [0-9]*' "$log" || true) | tail -1 | cut -d' ' -f2)
  result=clean
  if [[ $status -ne 0 ]]; then
    found=1
    result="FINDING (exit $status): $( (grep -a -m1 -E 'ERROR: |finding:|runtime error|SUMMARY' "$log" || true) | cut -c1-160)"
  fi
  summary+=("$(printf '%-18s %12s %8s  %s' "$t" "${execs:-?}" "${cov:-?}" "$result")")
  echo "fuzz_$t: ${execs:-?} executions (at most ${seconds} s), coverage ${cov:-?}: $result"
done
echo
printf '%-18s %12s %8s  %s\n' target executions coverage result
printf '%s\n' "${summary[@]}"
[[ $found -eq 0 ]] || { echo "fuzz.sh: findings above; inputs in $build/findings/, logs in $build/logs/" >&2; exit 1; }

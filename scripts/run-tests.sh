#!/usr/bin/env bash
# Set-up command 2: installs what is needed, checks the formatting, builds everything with
# warnings as errors, runs all tests (GUI and GL tests under a virtual X server), then every fuzz
# target briefly (scripts/fuzz.sh, 20 s each; THEAD_FUZZ_SECONDS). Tests that need ../shared/data
# skip when it is absent.
#
#   scripts/run-tests.sh [--no-fuzz] [--sanitize address|thread [--apps]]
#
# --sanitize address: the core's tests (no GUI) built with AddressSanitizer + UBSan into
# build-asan/ and run (a report fails its test; leaks too). --sanitize thread: the same under
# ThreadSanitizer into build-tsan/. Both run without ../shared/data (THEAD_SHARED_DATA=none: its
# fixtures would take an hour to build under the sanitizers); set THEAD_SHARED_DATA=DIR to use it.
# --apps: instead, the widgets' and the apps' tests (their worker threads) built with the GUI into
# build-asan-apps/ or build-tsan-apps/ and run under a virtual X server.
# Suppressions, if any: scripts/sanitizer-suppressions/.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
fuzz=1
sanitize=""
apps=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --no-fuzz) fuzz=0; shift ;;
    --sanitize) sanitize="$2"; shift 2 ;;
    --apps) apps=1; shift ;;
    -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
    *) echo "run-tests.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
  esac
done
bash "$root/scripts/install-deps.sh"
bash "$root/scripts/check-format.sh"
if [[ -n "$sanitize" ]]; then
  case "$sanitize" in address) dir=build-asan ;; thread) dir=build-tsan ;;
    *) echo "run-tests.sh: --sanitize address or thread" >&2; exit 2 ;; esac
  gui=OFF
  if [[ $apps -eq 1 ]]; then
    dir="$dir-apps" gui=ON
    export THEAD_TARGETS="thead widgets_tests examiner_tests closures_tests masks_tests preview_tests scanfit_tests"
  fi
  export THEAD_BUILD_DIR="${THEAD_BUILD_DIR:-$root/$dir}"
  bash "$root/scripts/build.sh" -DTHEAD_BUILD_TESTS=ON -DTHEAD_BUILD_BENCH=OFF -DTHEAD_BUILD_GUI="$gui" \
    -DTHEAD_SANITIZE="$sanitize"
  export THEAD_SHARED_DATA="${THEAD_SHARED_DATA:-none}"
  sup="$root/scripts/sanitizer-suppressions"
  export ASAN_OPTIONS="detect_leaks=1:${ASAN_OPTIONS:-}"
  export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:${UBSAN_OPTIONS:-}"
  [[ -f "$sup/lsan.supp" ]] && export LSAN_OPTIONS="suppressions=$sup/lsan.supp:${LSAN_OPTIONS:-}"
  [[ -f "$sup/tsan.supp" ]] && export TSAN_OPTIONS="suppressions=$sup/tsan.supp:halt_on_error=1:${TSAN_OPTIONS:-}"
  cd "$THEAD_BUILD_DIR"
  if [[ $apps -eq 1 ]]; then
    failed=0
    for t in widgets examiner closures masks preview scanfit; do
      args=()
      [[ $t != widgets ]] && args=(talent)  # the virtual talent's fixture (GRID's would take an hour)
      [[ $t == scanfit ]] && args=(synthetic)  # a synthetic scan with known truth
      echo "== ${t}_tests ${args[*]}"
      xvfb-run -a -s "-screen 0 1280x1024x24" "bin/${t}_tests" "${args[@]}" || failed=1
    done
    exit $failed
  else
    # A failed test is run once more: LeakSanitizer's own tracer crashed at the exit of passing
    # tests ("Tracer caught signal 11", docs/reliability.md; our mains now check leaks before
    # exit); a report of ours comes from the same input every run and fails twice.
    ctest --output-on-failure -j "$(nproc)" --timeout 3000 --repeat until-pass:2
  fi
  exit 0
fi
bash "$root/scripts/build.sh" -DTHEAD_BUILD_TESTS=ON -DTHEAD_BUILD_BENCH=ON -DTHEAD_WERROR=ON
(
  cd "${THEAD_BUILD_DIR:-$root/build}"
  xvfb-run -a -s "-screen 0 1280x1024x24" ctest --output-on-failure -j "$(nproc)"
)
if [[ $fuzz -eq 1 ]]; then
  bash "$root/scripts/fuzz.sh" --seconds "${THEAD_FUZZ_SECONDS:-20}"
fi

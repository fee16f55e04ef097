#!/usr/bin/env bash
# Configures and builds the project into build/ (or $THEAD_BUILD_DIR) with Ninja and ccache.
# Assumes the packages of scripts/install-deps.sh are installed. THEAD_TARGETS: only these
# targets (space-separated; default all).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${THEAD_BUILD_DIR:-$root/build}"
jobs="${THEAD_JOBS:-$(nproc)}"
# CI builds a fresh clone in a new folder each time: let ccache hit across folders.
export CCACHE_BASEDIR="$root" CCACHE_NOHASHDIR=1
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE="${THEAD_BUILD_TYPE:-RelWithDebInfo}" "$@"
# shellcheck disable=SC2086
cmake --build "$build" -j "$jobs" ${THEAD_TARGETS:+--target $THEAD_TARGETS}

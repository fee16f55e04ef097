#!/usr/bin/env bash
# Set-up command 1: installs what is needed, builds, and runs the main job on the built-in
# default data (`thead demo`), writing its files to thead-demo/.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bash "$root/scripts/install-deps.sh"
bash "$root/scripts/build.sh" -DTHEAD_BUILD_TESTS=OFF -DTHEAD_BUILD_BENCH=OFF
"${THEAD_BUILD_DIR:-$root/build}/bin/thead" demo -o "${THEAD_DEMO_DIR:-$root/thead-demo}"

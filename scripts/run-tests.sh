#!/usr/bin/env bash
# Set-up command 2: installs what is needed, checks the formatting, builds everything with
# warnings as errors, and runs all tests (GUI and GL tests under a virtual X server). Tests that
# need ../shared/data skip when it is absent.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bash "$root/scripts/install-deps.sh"
bash "$root/scripts/check-format.sh"
bash "$root/scripts/build.sh" -DTHEAD_BUILD_TESTS=ON -DTHEAD_BUILD_BENCH=ON -DTHEAD_WERROR=ON
cd "${THEAD_BUILD_DIR:-$root/build}"
xvfb-run -a -s "-screen 0 1280x1024x24" ctest --output-on-failure -j "$(nproc)"

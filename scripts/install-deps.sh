#!/usr/bin/env bash
# Installs every Debian 12 package that building, running and testing the project needs.
# Idempotent: run it again at any time; packages already installed are left as they are.
# Must run as root (or through sudo) on Debian 12 (bookworm).
set -euo pipefail

if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then exec sudo -E "$0" "$@"; fi
  echo "install-deps.sh: run as root (apt-get needs it)" >&2
  exit 1
fi

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config ccache git clang-format
  # fuzzing (scripts/fuzz.sh): clang 14 with libFuzzer and the sanitizers' runtimes
  clang libclang-rt-14-dev
  # Qt 6: widgets, OpenGL widgets, multimedia, charts
  qt6-base-dev qt6-base-dev-tools libqt6opengl6-dev qt6-multimedia-dev qt6-charts-dev libgl-dev
  # offscreen OpenGL without a window or GPU: EGL with Mesa (llvmpipe)
  libegl-dev libopengl-dev libegl-mesa0 libgl1-mesa-dri
  # vision and images
  libopencv-dev libopencv-contrib-dev opencv-data
  libopenimageio-dev openimageio-tools
  # geometry
  libglm-dev libopenmesh-dev libpcl-dev libeigen3-dev
  # media
  libavcodec-dev libavformat-dev libavutil-dev libswscale-dev libswresample-dev libavfilter-dev
  ffmpeg libsndfile1-dev
  # speech
  flite1-dev flite libpocketsphinx-dev pocketsphinx-en-us
  # storage, command line, JSON
  libsqlite3-dev sqlite3 libcli11-dev nlohmann-json3-dev
  # thead serve: HTTP (Boost.Beast, header-only)
  libboost-dev
  # thead newscast: RSS and Atom feeds
  libxml2-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev xvfb xauth praat chromium
  # word lists for corpus coverage (about 100K and 350K words)
  wamerican wamerican-huge
)

export DEBIAN_FRONTEND=noninteractive
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps.sh: all ${#packages[@]} packages already installed"
  exit 0
fi
echo "install-deps.sh: installing ${#missing[@]} packages: ${missing[*]}"
apt-get update
apt-get install -y --no-install-recommends "${missing[@]}"

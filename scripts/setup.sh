#!/usr/bin/env bash
# Installs (with apt-get, only what is missing) every Debian package vloc's build
# needs, then configures and builds a Release build into build/ (programs in
# build/bin/). Safe to run again: it skips what is already there.
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake pkg-config
  libopencv-dev libeigen3-dev
  libflatbuffers-dev flatbuffers-compiler
  libzstd-dev libxxhash-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  clang
  python3-numpy
  libcamera-dev libcpp-httplib-dev
  libcli11-dev nlohmann-json3-dev
  libexif-dev libjpeg-dev
  pybind11-dev python3-dev python3-pytest default-jdk-headless
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

BUILD_DIR=${VLOC_BUILD_DIR:-build}
JOBS=${VLOC_JOBS:-$(nproc)}
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release ${VLOC_CMAKE_ARGS:-} >/dev/null
cmake --build "$BUILD_DIR" -j "$JOBS"
echo "setup: built into $BUILD_DIR/ (programs in $BUILD_DIR/bin/)"

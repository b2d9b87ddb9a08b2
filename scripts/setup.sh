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
  libcamera-dev libcpp-httplib-dev libssl-dev openssl
  libcli11-dev nlohmann-json3-dev
  libexif-dev libjpeg-dev
  pybind11-dev python3-dev python3-pytest default-jdk-headless
)

source scripts/lib.sh
vloc_apt_install setup "${PACKAGES[@]}"

BUILD_DIR=${VLOC_BUILD_DIR:-build}
JOBS=${VLOC_JOBS:-$(nproc)}
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release ${VLOC_CMAKE_ARGS:-} >/dev/null
cmake --build "$BUILD_DIR" -j "$JOBS"
echo "setup: built into $BUILD_DIR/ (programs in $BUILD_DIR/bin/)"

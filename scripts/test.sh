#!/usr/bin/env bash
# Sets up (installs packages, builds) where needed, then runs every test through
# ctest, then a short libFuzzer run on map opening when clang is present.
# Tests that need ../shared/datasets skip with a message where it is absent.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh

BUILD_DIR=${VLOC_BUILD_DIR:-build}
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "${VLOC_TEST_JOBS:-2}"

if command -v clang++ >/dev/null 2>&1; then
  scripts/fuzz.sh "${VLOC_FUZZ_SECONDS:-30}"
else
  echo "test: clang++ not found; the fuzz run is skipped"
fi

#!/usr/bin/env bash
# The README's test command. Installs packages and builds where needed
# (scripts/setup.sh), runs a short libFuzzer pass of every fuzz target
# (VLOC_FUZZ_SECONDS each, default 5) when clang is present, then every test
# through ctest (its summary is the last line).
# Tests that need ../shared/datasets skip with a message where it is absent.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh

if command -v clang++ >/dev/null 2>&1; then
  scripts/fuzz.sh "${VLOC_FUZZ_SECONDS:-5}"
else
  echo "test: clang++ not found; the fuzz run is skipped"
fi

BUILD_DIR=${VLOC_BUILD_DIR:-build}
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "${VLOC_TEST_JOBS:-2}"

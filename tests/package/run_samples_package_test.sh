#!/usr/bin/env bash
# The samples as a user builds them, outside the tree: installs the build into
# a scratch prefix (cmake --install, whatever the install rules are), copies
# samples/ elsewhere, configures it as a project of its own against the prefix
# (find_package(vloc) through CMAKE_PREFIX_PATH), builds it, and runs
# capture_and_localize: its --help always, and on the virtual-gallery query,
# checked against the ground truth, when the dataset and the map are there.
# Usage: run_samples_package_test.sh BUILD_DIR SRC_DIR MAP QUERY_DIR
set -euo pipefail
build=$1 src=$2 map=$3 query=$4
work=$build/samples-package-test
rm -rf "$work"
mkdir -p "$work"
cmake --install "$build" --prefix "$work/prefix" >/dev/null
cp -r "$src/samples" "$work/samples"  # nothing of the tree beside it
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
# A sanitised build gives its compilers and -fsanitize flags (see
# run_package_test.sh): the samples must link the same sanitizer runtime.
san_args=()
if [ -n "${VLOC_PACKAGE_TEST_FLAGS:-}" ]; then
  f=$VLOC_PACKAGE_TEST_FLAGS
  san_args=(-DCMAKE_C_COMPILER="${VLOC_PACKAGE_TEST_CC:-cc}" -DCMAKE_CXX_COMPILER="${VLOC_PACKAGE_TEST_CXX:-c++}"
            -DCMAKE_C_FLAGS="$f" -DCMAKE_CXX_FLAGS="$f" -DCMAKE_EXE_LINKER_FLAGS="${VLOC_PACKAGE_TEST_LDFLAGS:-$f}"
            -DCMAKE_SHARED_LINKER_FLAGS="$f")
fi
cmake -S "$work/samples" -B "$work/build" -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" "${san_args[@]}" >"$work/configure.log" \
  || { cat "$work/configure.log"; exit 1; }
cmake --build "$work/build" -j 2 >"$work/build.log" || { cat "$work/build.log"; exit 1; }
bin=$work/build/capture_and_localize
[ -x "$bin" ] || { echo "FAIL: capture_and_localize was not built against the prefix"; exit 1; }
# It must run on the installed libraries, not on the build tree's.
ldd "$bin" | grep -E "libvloc(_platform)?\.so" >"$work/ldd.txt" || { echo "FAIL: capture_and_localize links no libvloc"; exit 1; }
cat "$work/ldd.txt"
if grep -v -- "$work/prefix/" "$work/ldd.txt" | grep -q .; then
  echo "FAIL: a vloc library does not come from $work/prefix"
  exit 1
fi
"$bin" --help >"$work/help.txt" || { echo "FAIL: --help exit status $?"; exit 1; }
grep -q "kapture:" "$work/help.txt" || { echo "FAIL: --help lists no kapture: source"; exit 1; }
echo "capture_and_localize --help: ok ($(grep -c ':  ' "$work/help.txt") sources)"
status=0
"$work/build/c_app" >/dev/null 2>&1 || status=$?
[ $status -eq 2 ] || { echo "FAIL: c_app without arguments exited $status, not 2 (usage)"; exit 1; }
if [ -d "$query" ] && [ -f "$map" ]; then
  python3 "$src/tests/platform/check_capture_and_localize.py" --bin "$bin" --map "$map" --query "$query"
else
  echo "SKIP the real run: $query or $map is absent"
fi

#!/usr/bin/env bash
# Installs the build into a scratch prefix, then builds a separate consumer
# project against it with find_package(vloc): the shared library (with
# OpenCV's and zstd's CMake packages made unfindable), the static library from
# a C and C++ project and from a C-only one, and the build tree itself
# (vloc_DIR=BUILD_DIR, no install); then a C99 program with pkg-config. Each
# runs on a map. Usage: run_package_test.sh BUILD_DIR SRC_DIR MAP
set -euo pipefail
build=$(cd "$1" && pwd) src=$(cd "$2" && pwd) map=$3
work=$build/package-test
prefix=$work/prefix
rm -rf "$work"
cmake --install "$build" --prefix "$prefix" >/dev/null
# A sanitised build (scripts/sanitize.sh) gives its compilers and -fsanitize
# flags (tests/c_api/CMakeLists.txt sets these): a consumer of sanitised
# libraries must link the same sanitizer runtime.
san_flags=${VLOC_PACKAGE_TEST_FLAGS:-}
san_args=()
if [ -n "$san_flags" ]; then
  san_args=(-DCMAKE_C_COMPILER="${VLOC_PACKAGE_TEST_CC:-cc}" -DCMAKE_CXX_COMPILER="${VLOC_PACKAGE_TEST_CXX:-c++}"
            -DCMAKE_C_FLAGS="$san_flags" -DCMAKE_CXX_FLAGS="$san_flags" -DCMAKE_EXE_LINKER_FLAGS="${VLOC_PACKAGE_TEST_LDFLAGS:-$san_flags}")
fi
status=0
run() {  # NAME CONFIGURE_ARGS...
  local name=$1
  shift
  local dir=$work/$name
  if ! cmake -S "$src/tests/package" -B "$dir" -DCMAKE_BUILD_TYPE=Release "${san_args[@]}" "$@" > "$dir.log" 2>&1 ||
     ! cmake --build "$dir" -j 2 >> "$dir.log" 2>&1; then
    cat "$dir.log"
    echo "FAIL $name: the consumer project did not build"
    status=1
    return
  fi
  local rc=0
  LD_LIBRARY_PATH="$prefix/lib:$build/lib:${LD_LIBRARY_PATH:-}" "$dir/consumer" "$map" > "$dir.out" 2>&1 || rc=$?
  if [ $rc -ne 0 ] && [ $rc -ne 77 ]; then
    cat "$dir.out"
    echo "FAIL $name: exit $rc"
    status=1
  else
    echo "ok   $name: $(head -1 "$dir.out")"
  fi
}
run shared -DCMAKE_PREFIX_PATH="$prefix" -DVLOC_CONSUMER=shared \
  -DCMAKE_DISABLE_FIND_PACKAGE_OpenCV=ON -DCMAKE_DISABLE_FIND_PACKAGE_zstd=ON
run static -DCMAKE_PREFIX_PATH="$prefix" -DVLOC_CONSUMER=static
run c-static -DCMAKE_PREFIX_PATH="$prefix" -DVLOC_CONSUMER=c-static
run build-tree -Dvloc_DIR="$build" -DVLOC_CONSUMER=shared
pc=$work/uses_pkgconfig
if PKG_CONFIG_PATH="$prefix/lib/pkgconfig" ${VLOC_PACKAGE_TEST_CC:-cc} ${VLOC_PACKAGE_TEST_LDFLAGS:-$san_flags} -std=c99 -Wall -Wextra -Werror -pedantic \
     "$src/tests/c_api/c99_map_info.c" -o "$pc" \
     $(PKG_CONFIG_PATH="$prefix/lib/pkgconfig" pkg-config --cflags --libs vloc); then
  rc=0
  LD_LIBRARY_PATH="$prefix/lib" "$pc" "$map" > "$pc.out" 2>&1 || rc=$?
  if [ $rc -ne 0 ] && [ $rc -ne 77 ]; then cat "$pc.out"; echo "FAIL pkg-config: exit $rc"; status=1
  else echo "ok   pkg-config: $(head -1 "$pc.out")"; fi
else
  echo "FAIL pkg-config: the C99 program did not compile"
  status=1
fi
exit $status

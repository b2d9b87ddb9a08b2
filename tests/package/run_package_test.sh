#!/usr/bin/env bash
# Installs the build into a scratch prefix, then builds a separate consumer
# project against it with find_package(vloc) (shared and static) and with
# pkg-config, and runs each on a map. Usage: run_package_test.sh BUILD_DIR SRC_DIR MAP
set -euo pipefail
build=$1 src=$2 map=$3
prefix=$build/package-test/prefix
rm -rf "$build/package-test"
cmake --install "$build" --prefix "$prefix" >/dev/null
cmake -S "$src/tests/package" -B "$build/package-test/consumer" -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build/package-test/consumer" -j 2 >/dev/null
export LD_LIBRARY_PATH="$prefix/lib:${LD_LIBRARY_PATH:-}"
status=0
for exe in uses_shared uses_static; do
  "$build/package-test/consumer/$exe" "$map" || status=$?
  [ $status -eq 0 ] || [ $status -eq 77 ] || { echo "$exe failed ($status)"; exit 1; }
done
PKG_CONFIG_PATH="$prefix/lib/pkgconfig" cc -std=c99 -Wall -Wextra -Werror -pedantic \
  "$src/tests/c_api/c99_map_info.c" -o "$build/package-test/uses_pkgconfig" \
  $(PKG_CONFIG_PATH="$prefix/lib/pkgconfig" pkg-config --cflags --libs vloc)
"$build/package-test/uses_pkgconfig" "$map" || status=$?
exit $status

#!/usr/bin/env bash
# Cross-compiles vloc for ARM Linux and tests it under qemu-user (toolchains/README.md).
#
#   scripts/cross-test.sh [aarch64] [armhf]        (no argument: aarch64)
#
# For each architecture it
#  1. installs (apt-get, only what is missing) the cross compiler, qemu-user,
#     debootstrap, djpeg and GNU time;
#  2. makes a Debian bookworm sysroot of the target's libraries once, in
#     build-cross-ARCH/sysroot: debootstrap --foreign downloads and checks them,
#     and the second stage is done on the host by unpacking the packages (see
#     make_sysroot for why Debian multiarch is not used);
#  3. configures and builds build-cross-ARCH/build with toolchains/*.cmake: the
#     shared libvloc, the unit tests, tests/c_api/c99_map_info, samples/c_app
#     and vloc-map, the map-packaging tool for the device;
#  4. runs the unit tests under qemu;
#  5. localises one virtual-gallery query under qemu with c_app, on a map built
#     by the host's vloc-map (build/; scripts/setup.sh first where it is
#     missing), and checks the position against the ground truth (0.25 m) and
#     against the host's c_app pose (the same to 1e-6 m: a map and a query give
#     one answer on every architecture);
#  5b. builds the same map on board: the target's vloc-map under qemu, with the
#     host's flags. Prints its time as a ratio to the host's and its peak memory
#     (qemu's included), checks that both maps verify on both machines, and that
#     the on-board map is the host's to the byte or, where floating point
#     differs, has the same 3D point count, keypoints with depth within 1% and
#     gives the host's localisation of the query (inliers within 2%, 1 mm);
#  6. builds the embedded profile (scripts/build-embedded.sh ARCH: a static
#     four-module OpenCV, no sysroot needed), localises the same query with its
#     c_app under qemu and checks the pose against the host's (1e-6 m);
#     VLOC_CROSS_PROFILES="debian" or "embedded" runs only one of the two;
#  7. measures the deployment footprint: stripped libvloc.so, its NEEDED
#     libraries and their closure (OpenCV's share), peak memory while localising,
#     and the extraction time under qemu as a ratio to the host's (one OpenCV
#     thread each; qemu timings say nothing about a phone's).
# Prints a summary; exits non-zero when anything failed. Reuses the sysroot and
# the build folder, so a second run takes a minute or two.
#
# Environment: VLOC_JOBS (2), VLOC_BUILD_DIR (host build, build),
# VLOC_DATASETS_DIR (../shared/datasets), VLOC_CROSS_QUERY (query timestamp,
# 267), VLOC_CROSS_TESTS (unit test targets), VLOC_DEBIAN_MIRROR
# (http://deb.debian.org/debian).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD

[ $# -eq 0 ] && set -- aarch64
JOBS=${VLOC_JOBS:-2}
HOST_BUILD=${VLOC_BUILD_DIR:-build}
DATASETS=${VLOC_DATASETS_DIR:-$ROOT/../shared/datasets}
DATASETS=$(cd "$DATASETS" 2>/dev/null && pwd || echo "$DATASETS")
VG=$DATASETS/virtual-gallery
QUERY_TS=${VLOC_CROSS_QUERY:-267}
MIRROR=${VLOC_DEBIAN_MIRROR:-http://deb.debian.org/debian}
SUITE=bookworm
# What the build finds in the sysroot. libopencv-dev, not just the four -dev
# packages libvloc links: Debian's OpenCVConfig.cmake is in libopencv-dev and
# checks that every module's library exists.
SYSROOT_PKGS=libopencv-dev,libzstd-dev,libxxhash-dev,libgtest-dev,libeigen3-dev,libflatbuffers-dev,libexif-dev,libcli11-dev,nlohmann-json3-dev
read -r -a UNIT_TESTS <<< "${VLOC_CROSS_TESTS:-map_test geometry_test kd_forest_test kapture_test confidence_test vp_test sim_test sift_test trajectory_test map_builder_test}"
OUT=$ROOT/build-cross        # map, query image, logs, footprint tables
mkdir -p "$OUT"
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"

RESULTS=()
FAILED=0
PASSED=0
record() {  # record ok|FAIL|skip TEXT
  local s=$1
  shift
  RESULTS+=("$(printf '%-4s %s' "$s" "$*")")
  case $s in
    ok) PASSED=$((PASSED + 1)) ;;
    FAIL) FAILED=$((FAILED + 1)) ;;
  esac
  echo "cross-test: $s: $*"
}

arch_vars() {  # sets TRIPLE DEBARCH QEMU TOOLCHAIN for $1
  case $1 in
    aarch64|arm64) TRIPLE=aarch64-linux-gnu DEBARCH=arm64 QEMU=qemu-aarch64 ;;
    armhf|arm) TRIPLE=arm-linux-gnueabihf DEBARCH=armhf QEMU=qemu-arm ;;
    *) echo "cross-test: unknown architecture '$1' (aarch64 or armhf)" >&2; exit 2 ;;
  esac
  TOOLCHAIN=$ROOT/toolchains/$TRIPLE.cmake
}

source scripts/lib.sh
install_missing() { vloc_apt_install cross-test "$@"; }

# The sysroot. Debian multiarch (dpkg --add-architecture arm64, apt-get install
# libopencv-core-dev:arm64 ...) is not usable on a machine that has the host's
# libopencv-dev: libopencv-features2d-dev pulls libopencv-imgcodecs-dev, which
# depends on libgdcm-dev, a Multi-Arch: no package, so apt would remove the
# amd64 libopencv-dev and 24 other host packages. A separate root avoids that.
# debootstrap's second stage runs the packages' maintainer scripts, which needs
# the target's binaries to run (binfmt_misc with qemu-user-static; not available
# in containers like this one). A sysroot needs only the files, so the second
# stage here unpacks every downloaded package, then does the two things the
# maintainer scripts would have done that the linker and the loader need:
# relative instead of absolute symlinks, and the libblas/liblapack alternatives.
make_sysroot() {
  local dir=$1 want="$SUITE $DEBARCH $SYSROOT_PKGS $MIRROR"
  if [ -f "$dir/.vloc-sysroot" ] && [ "$(cat "$dir/.vloc-sysroot")" = "$want" ]; then
    return 0
  fi
  echo "cross-test: debootstrap $SUITE $DEBARCH into $dir (about 250 MB from $MIRROR, once)"
  $SUDO rm -rf "$dir"
  if ! $SUDO debootstrap --arch="$DEBARCH" --foreign --variant=minbase \
         --include="$SYSROOT_PKGS" "$SUITE" "$dir" "$MIRROR" > "$dir.debootstrap.log" 2>&1; then
    tail -20 "$dir.debootstrap.log"
    return 1
  fi
  echo "cross-test: unpacking $(wc -l < "$dir/debootstrap/debpaths") packages into the sysroot"
  local pkg path
  while read -r pkg path; do
    dpkg-deb --fsys-tarfile "$dir$path" | $SUDO tar -C "$dir" --keep-directory-symlink -xf - \
      || { echo "cross-test: cannot unpack $pkg"; return 1; }
  done < "$dir/debootstrap/debpaths"
  local link target
  find "$dir" \( -path "$dir/proc" -o -path "$dir/sys" -o -path "$dir/dev" \) -prune \
       -o -type l -lname '/*' -print | while read -r link; do
    target=$(readlink "$link")
    $SUDO ln -snfr "$dir$target" "$link"
  done
  local alt lib
  for alt in blas lapack; do
    for lib in "$dir/usr/lib/$TRIPLE/$alt"/lib"$alt".so*; do
      [ -e "$lib" ] && $SUDO ln -snf "$alt/$(basename "$lib")" "$dir/usr/lib/$TRIPLE/$(basename "$lib")"
    done
  done
  $SUDO rm -f "$dir"/var/cache/apt/archives/*.deb
  echo "$want" | $SUDO tee "$dir/.vloc-sysroot" >/dev/null
}

target_exists() { grep -qx "\.\.\. $2" "$1/targets.txt"; }

max_rss_kb() { sed -n 's/^[[:space:]]*Maximum resident set size (kbytes): //p' "$1"; }
# build_peak_mb LOG: the peak vloc-map build printed ("  memory  peak N MB ...").
build_peak_mb() { sed -n 's/^ *memory *peak \([0-9]*\) MB.*/\1/p' "$1"; }
# wall_s TIMEFILE: GNU time's "Elapsed (wall clock) time (h:mm:ss or m:ss): M:SS.ss", in seconds.
wall_s() {
  sed -n 's/^[[:space:]]*Elapsed (wall clock) time.*): //p' "$1" |
    awk -F: '{ s = 0; for (i = 1; i <= NF; ++i) s = s * 60 + $i; printf "%.1f", s }'
}


# footprint LABEL ROOT TRIPLE LIBVLOC STRIP: a table on stdout.
footprint() {
  local label=$1 root=$2 triple=$3 lib=$4 strip=$5 tmp
  tmp=$(mktemp)
  "$strip" -o "$tmp" "$lib"
  printf '%s\n' "== $label: $(basename "$lib")"
  printf '  %-44s %10s\n' "libvloc.so (stripped)" "$(stat -c %s "$tmp")"
  printf '  %-44s %10s\n' "libvloc.so (as built, symbols)" "$(stat -c %s "$lib")"
  printf '  NEEDED: %s\n' "$(readelf -d "$tmp" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p' | tr '\n' ' ')"
  vloc_closure "$root" "$triple" "$tmp" | awk -v vloc="$(stat -c %s "$tmp")" '
    { n = $3; s = $1
      if ($2 == "MISSING") c = "MISSING " n
      else if (n ~ /^libopencv_/) c = "OpenCV modules (" n ")"
      else if (n ~ /^(libc\.so|libm\.so|libstdc\+\+|libgcc_s|ld-linux)/) c = "C/C++ runtime"
      else if (n ~ /^libzstd/) c = "zstd"
      else if (n ~ /^(libX|libxcb|libGL|libbsd|libmd\.)/) c = "OpenCV deps: X11/GLX (core OpenGL interop)"
      else if (n ~ /^(liblapack|libblas|libgfortran|libquadmath|libopenblas)/) c = "OpenCV deps: LAPACK/BLAS/gfortran"
      else c = "OpenCV deps: " n
      size[c] += s; count[c]++; total += s; libs++
      if (c ~ /^OpenCV/) { ocv += s; nocv++ }
      if (c != "C/C++ runtime") { noncrt += s } }
    END {
      for (c in size) printf "  %-44s %10d  (%d)\n", c, size[c], count[c] | "sort"
      close("sort")
      printf "  %-44s %10d  (%d libraries)\n", "libraries libvloc loads (NEEDED closure)", total, libs
      printf "  %-44s %10d  (%.2f MiB)\n", "libvloc.so and all it loads", total + vloc, (total + vloc) / 1048576
      printf "  %-44s %10d  (%d libraries)\n", "  of which OpenCV and what it pulls in", ocv, nocv
      printf "  %-44s %10d\n", "deployment beyond the C/C++ runtime", noncrt + vloc
      printf "  %-44s %10d  %5.1f%%\n", "  libvloc.so itself", vloc, 100 * vloc / (noncrt + vloc)
      printf "  %-44s %10d  %5.1f%%\n", "  OpenCV and what it pulls in", ocv, 100 * ocv / (noncrt + vloc) }'
  rm -f "$tmp"
}

# ---------------------------------------------------------------------------
# Host side: packages, the host build (for vloc-map), the map, the query image.
HOST_PKGS=(qemu-user debootstrap libjpeg-turbo-progs time python3 binutils file)
for a in "$@"; do
  arch_vars "$a"
  HOST_PKGS+=("g++-$TRIPLE")
done
install_missing "${HOST_PKGS[@]}"

if [ ! -f "$HOST_BUILD/CMakeCache.txt" ]; then
  echo "cross-test: no host build in $HOST_BUILD/: scripts/setup.sh"
  VLOC_BUILD_DIR=$HOST_BUILD VLOC_JOBS=$JOBS scripts/setup.sh
fi
HOST_TARGETS=(vloc-map vloc)
[ -f samples/c_app/c_app.c ] && HOST_TARGETS+=(c_app)
if cmake --build "$HOST_BUILD" -j "$JOBS" --target "${HOST_TARGETS[@]}" > "$OUT/host-build.log" 2>&1; then
  record ok "host: built ${HOST_TARGETS[*]} in $HOST_BUILD/"
else
  tail -30 "$OUT/host-build.log"
  record FAIL "host: cannot build ${HOST_TARGETS[*]} (see $OUT/host-build.log)"
fi

MAP=$OUT/vg.vloc
# The one map build both machines run (host and on-board vloc-map, same flags).
# SOURCE_DATE_EPOCH fixes the creation time a map records, the only thing that
# would otherwise differ between two builds of the same data.
MAP_BUILD_ARGS=(build --kapture "$VG/mapping" --gravity 0,1,0 --threads "$JOBS" --quiet)
export SOURCE_DATE_EPOCH=${SOURCE_DATE_EPOCH:-1766188800}
QUERY_PPM=""
if [ ! -d "$VG/mapping" ] || [ ! -d "$VG/query" ]; then
  record FAIL "no virtual-gallery dataset in $DATASETS (set VLOC_DATASETS_DIR)"
elif [ -x "$HOST_BUILD/bin/vloc-map" ]; then
  # Built every run (3 s): its time is the reference for the on-board build.
  HOST_MAP_S=""
  if /usr/bin/time -v -o "$OUT/vloc-map.time" "$HOST_BUILD/bin/vloc-map" "${MAP_BUILD_ARGS[@]}" \
       --out "$MAP" > "$OUT/vloc-map.log" 2>&1; then
    HOST_MAP_S=$(wall_s "$OUT/vloc-map.time")
    record ok "host: vloc-map built $MAP ($(stat -c %s "$MAP") bytes) in $HOST_MAP_S s, peak $(build_peak_mb "$OUT/vloc-map.log") MB"
    "$HOST_BUILD/bin/vloc-map" inspect --json "$MAP" > "$OUT/vg.inspect.json" 2> /dev/null || true
  else
    tail -20 "$OUT/vloc-map.log"
    record FAIL "host: vloc-map build failed (see $OUT/vloc-map.log)"
  fi
  # The query: image, intrinsics (kapture PINHOLE w h fx fy cx cy), accelerometer.
  Q=$VG/query/sensors
  QUERY_JPG=$(awk -F', *' -v t="$QUERY_TS" '$1 == t { print $3 }' "$Q/records_camera.txt")
  QUERY_CAM=$(awk -F', *' -v t="$QUERY_TS" '$1 == t { print $2 }' "$Q/records_camera.txt")
  QUERY_K=$(awk -F', *' -v c="$QUERY_CAM" '$1 == c { print $7, $8, $9, $10 }' "$Q/sensors.txt")
  QUERY_ACC=$(awk -F', *' -v t="$QUERY_TS" '$1 == t { print $3, $4, $5 }' "$Q/records_accelerometer.txt" 2>/dev/null || true)
  if [ -z "$QUERY_JPG" ] || [ -z "$QUERY_K" ]; then
    record FAIL "query $QUERY_TS not found in $Q"
  else
    QUERY_PPM=$OUT/query_$QUERY_TS.ppm
    djpeg -pnm "$Q/records_data/$QUERY_JPG" > "$QUERY_PPM"
  fi
fi

# localise LABEL LOGPREFIX CMD...: runs c_app under GNU time, checks the pose
# against the ground truth and, when SAME_AS names another c_app output, against
# that pose (1e-6 m).
localise() {
  local label=$1 log=$2 rc=0 same=()
  shift 2
  [ -n "${SAME_AS:-}" ] && same=(--same-as "$SAME_AS" --same-m "${SAME_M:-1e-6}")
  /usr/bin/time -v -o "$log.time" "$@" "$MAP" "$QUERY_PPM" $QUERY_K $QUERY_ACC > "$log.txt" 2> "$log.err" || rc=$?
  if [ $rc -ne 0 ]; then
    cat "$log.txt" "$log.err"
    record FAIL "$label: c_app exited $rc on query $QUERY_TS"
    return 1
  fi
  local check
  if check=$(python3 tests/cross/check_pose.py --query "$VG/query" --timestamp "$QUERY_TS" \
               --output "$log.txt" --max-m 0.25 "${same[@]}"); then
    record ok "$label: query $QUERY_TS localised, ${check#check_pose: ok: }; $(sed -n 's/^time: //p' "$log.txt") inside vloc_localize, peak RSS $(max_rss_kb "$log.time") KB"
  else
    cat "$log.txt"
    record FAIL "$label: $check"
    return 1
  fi
}

# memory_probe LABEL FOOTPRINT_FILE BINARY CC SYSROOT LIBDIR [EMULATOR...]: builds
# tests/cross/memory_probe.c against LIBDIR/libvloc.so, runs it on the query
# with one OpenCV thread, appends its per-step VmRSS/VmHWM to FOOTPRINT_FILE and
# sets EXTRACT_MS to its median extraction time.
memory_probe() {
  local label=$1 file=$2 bin=$3 cc=$4 sysroot=$5 libdir=$6 flags=()
  shift 6
  if [ -n "$sysroot" ]; then
    flags=(--sysroot="$sysroot" "-Wl,-rpath-link,$sysroot/usr/lib/$TRIPLE:$sysroot/lib/$TRIPLE")
  fi
  if ! "$cc" "${flags[@]}" -std=c99 -O2 -Wall -Wextra -Werror -pedantic -Isdk/include \
         tests/cross/memory_probe.c -L"$libdir" -lvloc -Wl,-rpath,"$libdir" -o "$bin" \
         > "$bin.log" 2>&1; then
    cat "$bin.log"
    record FAIL "$label: cannot build tests/cross/memory_probe.c"
    return 1
  fi
  EXTRACT_MS=""
  if OPENCV_FOR_THREADS_NUM=1 "$@" "$bin" "$MAP" "$QUERY_PPM" $QUERY_K $QUERY_ACC > "$bin.txt" 2>&1; then
    { echo "  memory_probe (${*:-native}), VmRSS/VmHWM after each step:"
      sed -n 's/^memory_probe: /    /p' "$bin.txt"; } >> "$file"
    EXTRACT_MS=$(sed -n 's/^memory_probe: times.*: extraction \([0-9.]*\) ms.*/\1/p' "$bin.txt")
    record ok "$label: memory_probe: peak $(grep 'localised (1st' "$bin.txt" | awk '{print $(NF-1)}') KB after one vloc_localize"
  else
    cat "$bin.txt"
    record FAIL "$label: memory_probe failed"
    return 1
  fi
}

FOOTPRINTS=()
HOST_EXTRACT_MS=""
RATIOS=()
if [ -f "$HOST_BUILD/lib/libvloc.so" ]; then
  footprint "x86-64 (host build $HOST_BUILD/)" "" x86_64-linux-gnu \
    "$(readlink -f "$HOST_BUILD/lib/libvloc.so")" strip > "$OUT/footprint-x86_64.txt"
  FOOTPRINTS+=("$OUT/footprint-x86_64.txt")
fi
if [ -n "$QUERY_PPM" ] && [ -x "$HOST_BUILD/bin/c_app" ] && [ -f "$MAP" ]; then
  localise "x86-64 host" "$OUT/x86_64-c_app" "$HOST_BUILD/bin/c_app" || true
  /usr/bin/time -v -o "$OUT/x86_64-c_app-idle.time" "$HOST_BUILD/bin/c_app" > /dev/null 2>&1 || true
  echo "  peak RSS localising query $QUERY_TS: $(max_rss_kb "$OUT/x86_64-c_app.time") KB;" \
       "c_app that only loads its libraries and exits: $(max_rss_kb "$OUT/x86_64-c_app-idle.time") KB" \
       >> "$OUT/footprint-x86_64.txt"
  memory_probe "x86-64 host" "$OUT/footprint-x86_64.txt" "$OUT/memory_probe-x86_64" gcc "" \
    "$HOST_BUILD/lib" && HOST_EXTRACT_MS=$EXTRACT_MS || true
fi

# ---------------------------------------------------------------------------
run_arch() {
  local arch=$1
  arch_vars "$arch"
  local dir=$ROOT/build-cross-$arch
  local sysroot=$dir/sysroot build=$dir/build
  mkdir -p "$dir"

  if ! make_sysroot "$sysroot"; then
    record FAIL "$arch: cannot make the $DEBARCH sysroot (see $sysroot.debootstrap.log)"
    return 1
  fi
  record ok "$arch: sysroot $sysroot ($(du -sh "$sysroot" 2>/dev/null | cut -f1))"

  if ! cmake -S . -B "$build" --toolchain "$TOOLCHAIN" -DCMAKE_SYSROOT="$sysroot" \
         -DCMAKE_BUILD_TYPE=Release -DVLOC_BUILD_TOOLS=ON -DVLOC_BUILD_BENCHMARKS=OFF \
         -DVLOC_BUILD_FUZZERS=OFF -DVLOC_SAMPLE_SERVER=OFF -DVLOC_PLATFORM_LIBCAMERA=OFF \
         -DVLOC_DATASETS_DIR="$DATASETS" \
         "-DCMAKE_CROSSCOMPILING_EMULATOR=$QEMU;-L;$sysroot" > "$dir/configure.log" 2>&1; then
    tail -30 "$dir/configure.log"
    record FAIL "$arch: cmake configure failed (see $dir/configure.log)"
    return 1
  fi
  cmake --build "$build" --target help > "$build/targets.txt"
  local targets=(vloc c99_map_info) tests=() t
  for t in "${UNIT_TESTS[@]}"; do
    if target_exists "$build" "$t"; then tests+=("$t"); else record skip "$arch: no target $t"; fi
  done
  target_exists "$build" c_app && targets+=(c_app)
  target_exists "$build" vloc-map && targets+=(vloc-map)
  targets+=("${tests[@]}")
  local t0=$SECONDS
  if ! cmake --build "$build" -j "$JOBS" --target "${targets[@]}" > "$dir/build.log" 2>&1; then
    grep -E 'error|Error' "$dir/build.log" | head -30
    record FAIL "$arch: build failed (see $dir/build.log)"
    return 1
  fi
  record ok "$arch: built ${targets[*]} ($((SECONDS - t0)) s)"
  local elf
  elf=$(file -b "$build/lib/libvloc.so" -L | cut -d, -f1-2)
  echo "cross-test: $arch: libvloc.so is $elf"

  local q=("$QEMU" -L "$sysroot") passed skipped
  for t in "${tests[@]}"; do
    t0=$SECONDS
    if "${q[@]}" "$build/bin/$t" --gtest_brief=1 > "$dir/$t.log" 2>&1; then
      passed=$(sed -n 's/^\[  PASSED  \] \([0-9]*\) tests\{0,1\}\..*/\1/p' "$dir/$t.log")
      skipped=$(sed -n 's/^\[  SKIPPED \] \([0-9]*\) tests\{0,1\}.*/\1/p' "$dir/$t.log")
      record ok "$arch: $t under $QEMU: ${passed:-?} passed${skipped:+, $skipped skipped} ($((SECONDS - t0)) s)"
    else
      tail -30 "$dir/$t.log"
      record FAIL "$arch: $t under $QEMU (see $dir/$t.log)"
    fi
  done

  if [ -f "$MAP" ]; then
    if "${q[@]}" "$build/bin/c99_map_info" "$MAP" > "$dir/c99_map_info.log" 2>&1; then
      record ok "$arch: c99_map_info under $QEMU: $(head -c 120 "$dir/c99_map_info.log")"
    else
      cat "$dir/c99_map_info.log"
      record FAIL "$arch: c99_map_info under $QEMU"
    fi
  fi

  footprint "$arch (cross build)" "$sysroot" "$TRIPLE" "$(readlink -f "$build/lib/libvloc.so")" \
    "$TRIPLE-strip" > "$OUT/footprint-$arch.txt"
  FOOTPRINTS+=("$OUT/footprint-$arch.txt")

  if [ ! -x "$build/bin/c_app" ]; then
    record FAIL "$arch: no c_app (samples/c_app): no localisation under qemu"
  elif [ -n "$QUERY_PPM" ] && [ -f "$MAP" ]; then
    local host_pose=""
    grep -q '^pose ' "$OUT/x86_64-c_app.txt" 2>/dev/null && host_pose=$OUT/x86_64-c_app.txt
    [ -z "$host_pose" ] && record FAIL "$arch: no host pose to compare with ($OUT/x86_64-c_app.txt)"
    if SAME_AS=$host_pose localise "$arch under $QEMU" "$dir/c_app" "${q[@]}" "$build/bin/c_app"; then
      /usr/bin/time -v -o "$dir/c_app-idle.time" "${q[@]}" "$build/bin/c_app" > /dev/null 2>&1 || true
      echo "  peak RSS localising query $QUERY_TS under $QEMU (qemu's own memory included):" \
           "$(max_rss_kb "$dir/c_app.time") KB; c_app that only loads its libraries and exits:" \
           "$(max_rss_kb "$dir/c_app-idle.time") KB" >> "$OUT/footprint-$arch.txt"
    fi
    if memory_probe "$arch under $QEMU" "$OUT/footprint-$arch.txt" "$build/bin/memory_probe" \
         "$TRIPLE-gcc" "$sysroot" "$build/lib" "${q[@]}" && [ -n "$EXTRACT_MS" ] &&
       [ -n "$HOST_EXTRACT_MS" ]; then
      RATIOS+=("$(awk -v a="$EXTRACT_MS" -v h="$HOST_EXTRACT_MS" -v l="$arch under $QEMU" \
                 'BEGIN { printf "%s: extraction takes %.1f times the host'"'"'s", l, a / h }')")
    fi
  fi

  if [ ! -x "$build/bin/vloc-map" ]; then
    record FAIL "$arch: no vloc-map was built for the target"
  elif [ -n "$QUERY_PPM" ] && [ -f "$MAP" ] && [ -f "$OUT/x86_64-c_app.txt" ]; then
    onboard_map "$arch" "$build/bin/vloc-map" "${q[@]}" || true
  fi
}

# onboard_map ARCH BIN QEMU...: the target's own vloc-map builds the
# virtual-gallery map under qemu with the host's flags; the map must verify on
# both machines and match the host's: to the byte, or (floating point differs
# legitimately between the machines) in its point count, keypoints with depth
# (1%) and the host c_app's localisation of the query on it (inliers within 2%,
# position within 1 mm of the host map's; tests/cross/compare_maps.py). On
# every target the query on the on-board map must also be right against the
# ground truth (0.25 m, 2 degrees). armhf is held to that and to the map's
# counts only: its SIFT finds a few keypoints more or fewer than the host's
# (9987 against 9981 on this map, measured), so its localisation differs by
# more than rounding (printed as notes). aarch64's keypoints are the host's.
onboard_map() {
  local arch=$1 bin=$2 dir
  shift 2
  dir=$(dirname "$(dirname "$bin")")/onboard-map
  mkdir -p "$dir"
  local map=$dir/vg-$arch.vloc
  rm -f "$map"
  if ! /usr/bin/time -v -o "$dir/build.time" "$@" "$bin" "${MAP_BUILD_ARGS[@]}" --out "$map" \
       > "$dir/build.log" 2>&1; then
    tail -20 "$dir/build.log"
    record FAIL "$arch: vloc-map build under $QEMU failed (see $dir/build.log)"
    return 1
  fi
  local s ratio=""
  s=$(wall_s "$dir/build.time")
  [ -n "$HOST_MAP_S" ] && ratio=$(awk -v a="$s" -v h="$HOST_MAP_S" 'BEGIN { printf ", %.1f times the host'"'"'s %s s", a / h, h }')
  # The build's own peak (its "memory  peak N MB" line): GNU time's maximum
  # misses the early stages, since the build restarts the kernel's high-water
  # mark at each stage to measure it.
  record ok "$arch: vloc-map built the virtual-gallery map under $QEMU in $s s$ratio;" \
    "peak $(build_peak_mb "$dir/build.log") MB (qemu's own memory included; host $(build_peak_mb "$OUT/vloc-map.log") MB)"
  if "$@" "$bin" verify "$map" > "$dir/verify-target.log" 2>&1 &&
     "$@" "$bin" verify "$MAP" >> "$dir/verify-target.log" 2>&1 &&
     "$HOST_BUILD/bin/vloc-map" verify "$map" > "$dir/verify-host.log" 2>&1; then
    record ok "$arch: both maps verify under $QEMU and the host verifies the $arch map"
  else
    cat "$dir"/verify-*.log
    record FAIL "$arch: a map does not verify (see $dir/verify-*.log)"
    return 1
  fi
  local identical=()
  if cmp -s "$map" "$MAP"; then
    identical=(--identical)
    record ok "$arch: the on-board map is the host's to the byte ($(stat -c %s "$map") bytes)"
  fi
  "$HOST_BUILD/bin/vloc-map" inspect --json "$map" > "$dir/inspect.json"
  "$HOST_BUILD/bin/c_app" "$map" "$QUERY_PPM" $QUERY_K $QUERY_ACC > "$dir/c_app-host.txt" 2>&1 || true
  local check loose=()
  [ "$arch" = armhf ] && loose=(--report-localisation)
  if check=$(python3 tests/cross/check_pose.py --query "$VG/query" --timestamp "$QUERY_TS" \
               --output "$dir/c_app-host.txt" --max-m 0.25 --max-deg 2); then
    record ok "$arch: query $QUERY_TS on the on-board map: ${check#check_pose: ok: }"
  else
    cat "$dir/c_app-host.txt"
    record FAIL "$arch: query $QUERY_TS on the on-board map: $check"
  fi
  if python3 tests/cross/compare_maps.py --host-json "$OUT/vg.inspect.json" \
       --target-json "$dir/inspect.json" --host-app "$OUT/x86_64-c_app.txt" \
       --target-app "$dir/c_app-host.txt" "${identical[@]}" "${loose[@]}" > "$dir/compare.txt" 2>&1; then
    record ok "$arch: on-board map against the host's: $(sed -n 's/^compare_maps: \(ok: \)\{0,1\}//p' "$dir/compare.txt" | paste -sd ';' | sed 's/;/; /g')"
  else
    cat "$dir/compare.txt"
    record FAIL "$arch: the on-board map differs from the host's beyond the tolerances (see $dir/compare.txt)"
  fi
}

# The embedded profile (scripts/build-embedded.sh): libvloc with a static
# four-module OpenCV, whose only NEEDED entries are the C and C++ runtimes. It
# needs no sysroot: qemu finds those in the cross compiler's own folder.
run_embedded() {
  local arch=$1 runtime q cc strip
  if [ "$arch" = host ]; then
    TRIPLE=$(gcc -dumpmachine) QEMU=native runtime="" q=() cc=gcc strip=strip
  else
    arch_vars "$arch"
    runtime=/usr/$TRIPLE q=("$QEMU" -L "$runtime") cc=$TRIPLE-gcc strip=$TRIPLE-strip
  fi
  local dir=$ROOT/build-embedded-$arch t0=$SECONDS
  if ! scripts/build-embedded.sh "$arch" > "$OUT/build-embedded-$arch.log" 2>&1; then
    tail -30 "$OUT/build-embedded-$arch.log"
    record FAIL "$arch embedded: scripts/build-embedded.sh $arch failed (see $OUT/build-embedded-$arch.log)"
    return 1
  fi
  record ok "$arch embedded: scripts/build-embedded.sh $arch ($((SECONDS - t0)) s)"
  footprint "$arch embedded profile (build-embedded-$arch/)" "$runtime" "$TRIPLE" \
    "$(readlink -f "$dir/lib/libvloc.so")" "$strip" > "$OUT/footprint-$arch-embedded.txt"
  FOOTPRINTS+=("$OUT/footprint-$arch-embedded.txt")
  local needed
  needed=$(readelf -d "$dir/lib/libvloc.so" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p' | tr '\n' ' ')
  if echo "$needed" | grep -qvE '^((libc|libm|libstdc\+\+|libgcc_s|ld-linux[a-z0-9-]*)\.so[.0-9]* ?)+$'; then
    record FAIL "$arch embedded: libvloc.so needs more than the C and C++ runtimes: $needed"
  else
    record ok "$arch embedded: NEEDED is the C and C++ runtimes only: $needed"
  fi
  [ -n "$QUERY_PPM" ] && [ -f "$MAP" ] || return 0
  local host_pose=""
  grep -q '^pose ' "$OUT/x86_64-c_app.txt" 2>/dev/null && host_pose=$OUT/x86_64-c_app.txt
  [ -z "$host_pose" ] && record FAIL "$arch embedded: no host pose to compare with ($OUT/x86_64-c_app.txt)"
  # The same pose as the host's to 1e-6 m, as the Debian builds give it; armhf
  # without NEON (Debian's armhf baseline, which this OpenCV keeps) rounds
  # differently in the vector code's scalar fallbacks: 1.8e-6 m apart was
  # measured, so 1e-4 m there.
  local same_m=1e-6 under="under $QEMU (qemu's own memory included)"
  [ "$arch" = armhf ] && same_m=1e-4
  [ "$arch" = host ] && under="(native)"
  if SAME_AS=$host_pose SAME_M=$same_m localise "$arch embedded under $QEMU" \
       "$OUT/$arch-embedded-c_app" "${q[@]}" "$dir/bin/c_app"; then
    /usr/bin/time -v -o "$OUT/$arch-embedded-c_app-idle.time" "${q[@]}" "$dir/bin/c_app" > /dev/null 2>&1 || true
    echo "  peak RSS localising query $QUERY_TS $under:" \
         "$(max_rss_kb "$OUT/$arch-embedded-c_app.time") KB; c_app that only loads its libraries and" \
         "exits: $(max_rss_kb "$OUT/$arch-embedded-c_app-idle.time") KB" >> "$OUT/footprint-$arch-embedded.txt"
  fi
  if memory_probe "$arch embedded under $QEMU" "$OUT/footprint-$arch-embedded.txt" \
       "$OUT/memory_probe-$arch-embedded" "$cc" "" "$dir/lib" "${q[@]}" &&
     [ -n "$EXTRACT_MS" ] && [ -n "$HOST_EXTRACT_MS" ]; then
    RATIOS+=("$(awk -v a="$EXTRACT_MS" -v h="$HOST_EXTRACT_MS" -v l="$arch embedded under $QEMU" \
               'BEGIN { printf "%s: extraction takes %.2f times the host'"'"'s", l, a / h }')")
  fi
}

# VLOC_CROSS_PROFILES: "debian" (the sysroot build against Debian's OpenCV),
# "embedded" (scripts/build-embedded.sh, for the host too, run natively), or
# both (the default).
PROFILES=${VLOC_CROSS_PROFILES:-debian embedded}
case " $PROFILES " in *" embedded "*) run_embedded host || true ;; esac
for a in "$@"; do
  case " $PROFILES " in *" debian "*) run_arch "$a" || true ;; esac
  case " $PROFILES " in *" embedded "*) run_embedded "$a" || true ;; esac
done

echo
echo "================ cross-test summary ================"
printf '%s\n' "${RESULTS[@]}"
echo
for f in "${FOOTPRINTS[@]}"; do cat "$f"; echo; done
if [ ${#RATIOS[@]} -gt 0 ]; then
  echo "extraction time, median of 5 calls, one OpenCV thread, as a ratio to the x86-64 host's"
  echo "(an emulator's timing, not a phone's):"
  printf '  %s\n' "${RATIOS[@]}"
  echo
fi
echo "cross-test: $PASSED passed, $FAILED failed"
[ "$FAILED" -eq 0 ]

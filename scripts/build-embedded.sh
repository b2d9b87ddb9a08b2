#!/usr/bin/env bash
# The embedded build profile: one libvloc.so whose only NEEDED entries are the
# C and C++ runtimes, for a phone or a robot.
#
#   scripts/build-embedded.sh [host|aarch64|armhf]      (no argument: host)
#
# Debian's OpenCV is built for a desktop: it pulls in LAPACK, BLAS, gfortran,
# GDAL, FFmpeg and X11/GL interop that vloc never calls. This script builds
# OpenCV 4.6 from Debian's own source package instead, as static, position-
# independent libraries with only the modules libvloc uses (core, imgproc,
# features2d, calib3d, and flann, which calib3d needs), and with LAPACK, BLAS,
# TBB, IPP, OpenCL, GL, GTK, video, highgui and imgcodecs left out. zlib (which
# OpenCV's core needs) and zstd (the map's compression) come from their Debian
# source packages too, because Debian's static archives are not PIC. Every
# object is built with -ffunction-sections -fdata-sections and libvloc.so is
# linked with --gc-sections and the version script, so it keeps only the code
# that the C API reaches.
#
# Steps:
#  1. installs (apt-get, only what is missing) the compiler (the cross compiler
#     for aarch64 and armhf), cmake, dpkg-dev and qemu-user for the cross
#     targets;
#  2. downloads and unpacks the three source packages once, into
#     build-embedded-src/, with a private apt source list (a deb-src entry for
#     bookworm), so the machine's own apt configuration is not touched;
#  3. builds zlib, zstd and OpenCV into build-embedded-TARGET/prefix/, once:
#     a stamp holds the configuration, so a second run skips them;
#  4. builds libvloc (VLOC_EMBEDDED=ON) and c_app against that prefix, and puts
#     build-embedded-TARGET/lib/libvloc.so (stripped), include/ and bin/c_app
#     in place;
#  5. prints the footprint: the library's size, its NEEDED entries, and its
#     loaded closure (the C and C++ runtimes and the loader included) into
#     build-embedded-TARGET/footprint.txt.
# scripts/cross-test.sh --embedded runs the result under qemu and compares its
# pose with the host's.
#
# Environment: VLOC_JOBS (nproc), VLOC_DEBIAN_MIRROR (http://deb.debian.org/debian),
# VLOC_EMBEDDED_OPENCV_OPT (OpenCV's optimisation flag, -O2: smaller; -O3: faster).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
TARGET=${1:-host}
JOBS=${VLOC_JOBS:-$(nproc)}
MIRROR=${VLOC_DEBIAN_MIRROR:-http://deb.debian.org/debian}
SUITE=bookworm
SRC=$ROOT/build-embedded-src

log() { echo "build-embedded: $*"; }
die() { echo "build-embedded: $*" >&2; exit 1; }

case $TARGET in
  host) TRIPLE=$(gcc -dumpmachine) PROCESSOR=$(uname -m) CROSS_PKGS=() ;;
  aarch64|arm64) TARGET=aarch64 TRIPLE=aarch64-linux-gnu PROCESSOR=aarch64
                 CROSS_PKGS=(g++-aarch64-linux-gnu qemu-user) ;;
  armhf|arm) TARGET=armhf TRIPLE=arm-linux-gnueabihf PROCESSOR=armv7-a
             CROSS_PKGS=(g++-arm-linux-gnueabihf qemu-user) ;;
  *) die "unknown target '$TARGET': say host, aarch64 or armhf" ;;
esac
OUT=$ROOT/build-embedded-$TARGET
PREFIX=$OUT/prefix

# 1. Packages.
PACKAGES=(build-essential cmake pkg-config dpkg-dev xz-utils bzip2 libeigen3-dev
          libflatbuffers-dev flatbuffers-compiler libxxhash-dev binutils "${CROSS_PKGS[@]}")
source scripts/lib.sh
vloc_apt_install build-embedded "${PACKAGES[@]}"
if [ "$TARGET" = host ]; then
  CC=gcc CXX=g++ STRIP=strip READELF=readelf
else
  CC=$TRIPLE-gcc CXX=$TRIPLE-g++ STRIP=$TRIPLE-strip READELF=$TRIPLE-readelf
fi
LAUNCHER=()
command -v ccache >/dev/null 2>&1 && LAUNCHER=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
SECTIONS="-ffunction-sections -fdata-sections"

# A toolchain file for this target: the cross compiler, libraries found only in
# the prefix, header-only packages (Eigen, FlatBuffers, xxHash) from the host.
mkdir -p "$OUT"
TOOLCHAIN=$OUT/toolchain.cmake
{
  if [ "$TARGET" != host ]; then
    echo "set(CMAKE_SYSTEM_NAME Linux)"
    echo "set(CMAKE_SYSTEM_PROCESSOR $PROCESSOR)"
  fi
  echo "set(CMAKE_C_COMPILER $CC)"
  echo "set(CMAKE_CXX_COMPILER $CXX)"
  echo "set(CMAKE_FIND_ROOT_PATH $PREFIX)"
  echo "set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)"
  echo "set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)"
  echo "set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)"
  echo "set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)"
} > "$TOOLCHAIN.new"
cmp -s "$TOOLCHAIN.new" "$TOOLCHAIN" 2>/dev/null && rm "$TOOLCHAIN.new" || mv "$TOOLCHAIN.new" "$TOOLCHAIN"

# 2. Sources, from Debian's archive through a private source list.
fetch_sources() {
  [ -f "$SRC/.fetched" ] && return 0
  log "downloading the opencv, zlib and libzstd source packages from $MIRROR (about 130 MB, once)"
  rm -rf "$SRC"
  mkdir -p "$SRC/apt/parts" "$SRC/apt/lists/partial" "$SRC/apt/cache/archives/partial" "$SRC/dl"
  cat > "$SRC/apt/parts/debian-src.sources" <<EOF
Types: deb-src
URIs: $MIRROR
Suites: $SUITE $SUITE-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
  local apt=(apt-get -q -o Dir::Etc::SourceList=/dev/null -o "Dir::Etc::SourceParts=$SRC/apt/parts"
             -o "Dir::State::Lists=$SRC/apt/lists" -o "Dir::Cache=$SRC/apt/cache"
             -o APT::Sandbox::User=root)
  "${apt[@]}" update > "$SRC/apt.log" 2>&1 || { tail -5 "$SRC/apt.log"; die "apt-get update of the deb-src list failed"; }
  (cd "$SRC/dl" && "${apt[@]}" source --download-only opencv zlib libzstd) >> "$SRC/apt.log" 2>&1 \
    || { tail -5 "$SRC/apt.log"; die "apt-get source failed (see $SRC/apt.log)"; }
  local dsc name
  for name in opencv zlib libzstd; do
    dsc=$(ls "$SRC/dl/${name}_"*.dsc | head -1)
    log "unpacking $(basename "$dsc")"
    (cd "$SRC" && dpkg-source --no-check -x "$dsc" "$name") >> "$SRC/apt.log" 2>&1 \
      || die "dpkg-source -x $dsc failed (see $SRC/apt.log)"
  done
  rm -rf "$SRC/opencv/contrib"  # the extra modules: vloc uses none
  touch "$SRC/.fetched"
}
fetch_sources

# Runs a step once per configuration: skips it when the stamp holds the same text.
stamped() {  # NAME CONFIG_TEXT COMMAND...
  local name=$1 config=$2
  shift 2
  local stamp=$PREFIX/.$name.stamp
  if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$config" ]; then
    log "$name: up to date"
    return 0
  fi
  local start=$(date +%s)
  log "$name: building (log in $OUT/$name.log)"
  "$@" > "$OUT/$name.log" 2>&1 || { tail -30 "$OUT/$name.log"; die "$name failed (see $OUT/$name.log)"; }
  mkdir -p "$PREFIX"
  echo "$config" > "$stamp"
  log "$name: built in $(( $(date +%s) - start )) s"
}

# 3a. zlib: only the library (OpenCV's core uses it for compressed FileStorage).
build_zlib() {
  local b=$OUT/zlib-build
  rm -rf "$b"
  mkdir -p "$b" "$PREFIX/lib" "$PREFIX/include"
  local f objs=()
  for f in adler32 crc32 deflate infback inffast inflate inftrees trees zutil compress uncompr \
           gzclose gzlib gzread gzwrite; do
    $CC -O2 -fPIC $SECTIONS -DHAVE_UNISTD_H -DHAVE_STDARG_H -c "$SRC/zlib/$f.c" -o "$b/$f.o"
    objs+=("$b/$f.o")
  done
  rm -f "$PREFIX/lib/libz.a"
  ${CC%gcc}ar rcs "$PREFIX/lib/libz.a" "${objs[@]}"
  cp "$SRC/zlib/zlib.h" "$SRC/zlib/zconf.h" "$PREFIX/include/"
}
# 3b. zstd: its CMake build, static only, PIC.
build_zstd() {
  local b=$OUT/zstd-build
  rm -rf "$b"
  cmake -S "$SRC/libzstd/build/cmake" -B "$b" --toolchain "$TOOLCHAIN" "${LAUNCHER[@]}" \
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$PREFIX" -DCMAKE_INSTALL_LIBDIR=lib \
    -DCMAKE_POSITION_INDEPENDENT_CODE=ON -DCMAKE_C_FLAGS="$SECTIONS" \
    -DZSTD_BUILD_SHARED=OFF -DZSTD_BUILD_STATIC=ON -DZSTD_BUILD_PROGRAMS=OFF \
    -DZSTD_BUILD_TESTS=OFF -DZSTD_BUILD_CONTRIB=OFF -DZSTD_LEGACY_SUPPORT=OFF \
    -DZSTD_MULTITHREAD_SUPPORT=OFF
  cmake --build "$b" -j "$JOBS"
  cmake --install "$b"
}
# 3c. OpenCV: four modules (and flann), static, no optional backend at all.
# -O2 by default, for size. On the x86-64 host -O3 made libvloc 6,392,624 bytes
# instead of 4,643,632 and extraction 0.945 times the Debian-OpenCV build's
# instead of 1.126 (medians of 9 interleaved memory_probe runs).
OPENCV_OPT=${VLOC_EMBEDDED_OPENCV_OPT:--O2}
OPENCV_ARGS=(
  -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$PREFIX" -DCMAKE_INSTALL_LIBDIR=lib
  -DCMAKE_C_FLAGS="$SECTIONS" -DCMAKE_CXX_FLAGS="$SECTIONS"
  -DBUILD_SHARED_LIBS=OFF -DENABLE_PIC=ON -DBUILD_LIST=core,imgproc,features2d,calib3d
  -DBUILD_TESTS=OFF -DBUILD_PERF_TESTS=OFF -DBUILD_EXAMPLES=OFF -DBUILD_DOCS=OFF
  -DBUILD_opencv_apps=OFF -DBUILD_JAVA=OFF -DBUILD_opencv_python2=OFF -DBUILD_opencv_python3=OFF
  -DBUILD_ZLIB=OFF -DZLIB_LIBRARY="$PREFIX/lib/libz.a" -DZLIB_INCLUDE_DIR="$PREFIX/include"
  -DCMAKE_CXX_FLAGS_RELEASE="$OPENCV_OPT -DNDEBUG" -DCMAKE_C_FLAGS_RELEASE="$OPENCV_OPT -DNDEBUG"
  -DPARALLEL_ENABLE_PLUGINS=OFF -DBUILD_ITT=OFF -DCV_TRACE=OFF -DOPENCV_GENERATE_PKGCONFIG=OFF -DINSTALL_C_EXAMPLES=OFF
  -DWITH_LAPACK=OFF -DWITH_EIGEN=OFF -DWITH_TBB=OFF -DWITH_IPP=OFF -DWITH_OPENCL=OFF
  -DWITH_OPENGL=OFF -DWITH_GTK=OFF -DWITH_QT=OFF -DWITH_VTK=OFF -DWITH_ITT=OFF -DWITH_OPENMP=OFF
  -DWITH_PTHREADS_PF=ON -DWITH_CUDA=OFF -DWITH_VA=OFF -DWITH_VA_INTEL=OFF -DWITH_FFMPEG=OFF
  -DWITH_GSTREAMER=OFF -DWITH_V4L=OFF -DWITH_1394=OFF -DWITH_PROTOBUF=OFF -DWITH_ADE=OFF
  -DWITH_QUIRC=OFF -DWITH_CAROTENE=OFF -DWITH_JPEG=OFF -DWITH_PNG=OFF -DWITH_TIFF=OFF
  -DWITH_WEBP=OFF -DWITH_OPENJPEG=OFF -DWITH_JASPER=OFF -DWITH_OPENEXR=OFF -DWITH_GDAL=OFF
  -DWITH_GDCM=OFF -DWITH_GPHOTO2=OFF -DWITH_OPENVX=OFF -DWITH_HALIDE=OFF -DWITH_VULKAN=OFF
  -DWITH_IMGCODEC_HDR=OFF -DWITH_IMGCODEC_SUNRASTER=OFF -DWITH_IMGCODEC_PXM=OFF
  -DWITH_IMGCODEC_PFM=OFF -DWITH_ONNX=OFF -DWITH_TIMVX=OFF -DWITH_OBSENSOR=OFF
)
build_opencv() {
  local b=$OUT/opencv-build
  rm -rf "$b"
  cmake -S "$SRC/opencv" -B "$b" --toolchain "$TOOLCHAIN" "${LAUNCHER[@]}" "${OPENCV_ARGS[@]}"
  cmake --build "$b" -j "$JOBS"
  cmake --install "$b"
}
stamped zlib "$CC $SECTIONS $(ls "$SRC/dl" | grep '^zlib_.*dsc')" build_zlib
stamped zstd "$CC $SECTIONS $(ls "$SRC/dl" | grep '^libzstd_.*dsc')" build_zstd
stamped opencv "$CXX ${OPENCV_ARGS[*]} $(ls "$SRC/dl" | grep '^opencv_.*dsc')" build_opencv

# 4. libvloc and c_app.
VB=$OUT/vloc-build
start=$(date +%s)
log "libvloc: building (log in $OUT/vloc.log)"
if ! { cmake -S "$ROOT" -B "$VB" --toolchain "$TOOLCHAIN" "${LAUNCHER[@]}" \
         -DCMAKE_BUILD_TYPE=Release -DVLOC_EMBEDDED=ON \
         -DOpenCV_DIR="$PREFIX/lib/cmake/opencv4" -Dzstd_DIR="$PREFIX/lib/cmake/zstd" &&
       cmake --build "$VB" -j "$JOBS" --target vloc c_app; } > "$OUT/vloc.log" 2>&1; then
  tail -30 "$OUT/vloc.log"
  die "libvloc failed (see $OUT/vloc.log)"
fi
log "libvloc: built in $(( $(date +%s) - start )) s"
mkdir -p "$OUT/lib" "$OUT/bin" "$OUT/include"
so=$(readlink -f "$VB/lib/libvloc.so")
soname=$($READELF -d "$so" | sed -n 's/.*(SONAME).*\[\(.*\)\]/\1/p')
rm -f "$OUT"/lib/libvloc.so*
$STRIP --strip-unneeded -o "$OUT/lib/$soname" "$so"
ln -sf "$soname" "$OUT/lib/libvloc.so"
$STRIP -o "$OUT/bin/c_app" "$VB/bin/c_app"
cp -r "$ROOT/sdk/include/vloc" "$OUT/include/"

# 5. Footprint: NEEDED, and the closure the loader maps. The runtimes of
# Debian's packages are stripped already; the loader is libc's NEEDED entry.
runtime_root=""
[ "$TARGET" = host ] || runtime_root=/usr/$TRIPLE
{
  total=$(stat -c %s "$OUT/lib/$soname")
  echo "embedded profile, $TARGET ($TRIPLE)"
  printf '  %-28s %10s\n' "file" "bytes"
  printf '  %-28s %10d\n' "libvloc.so (stripped)" "$total"
  while read -r size path name; do
    [ "$path" = MISSING ] && die "cannot find $name, which libvloc needs, under '$runtime_root'"
    total=$((total + size))
    printf '  %-28s %10d\n' "$name" "$size"
  done < <(vloc_closure "$runtime_root" "$TRIPLE" "$OUT/lib/libvloc.so")
  printf '  %-28s %10d  (%s MiB)\n' "closure" "$total" "$(awk -v b="$total" 'BEGIN { printf "%.2f", b / 1048576 }')"
  echo "  NEEDED: $($READELF -d "$OUT/lib/libvloc.so" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p' | tr '\n' ' ')"
} | tee "$OUT/footprint.txt"
log "done: $OUT/lib/libvloc.so, $OUT/include/, $OUT/bin/c_app"

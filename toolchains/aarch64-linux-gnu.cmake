# 64-bit ARM Linux (arm64, AArch64) with Debian's g++-aarch64-linux-gnu.
#
#   cmake -S . -B build-arm64 --toolchain toolchains/aarch64-linux-gnu.cmake \
#         -DCMAKE_SYSROOT=/path/to/arm64-root            # or multiarch: no sysroot
#
# README.md beside this file says how to get the target's libraries, how to run
# the result under qemu-aarch64, and what was tested.
set(VLOC_CROSS_TRIPLE aarch64-linux-gnu)
set(VLOC_CROSS_PROCESSOR aarch64)
include(${CMAKE_CURRENT_LIST_DIR}/debian-cross.cmake)

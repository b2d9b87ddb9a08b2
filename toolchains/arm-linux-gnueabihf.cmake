# 32-bit ARM Linux, hard-float (Debian armhf: ARMv7-A, VFPv3-D16, Thumb-2) with
# Debian's g++-arm-linux-gnueabihf. Its defaults are Debian's armhf baseline;
# a build for a particular core (NEON, -mcpu=cortex-a7, ...) passes its own
# flags (CMAKE_CXX_FLAGS), which this file leaves alone.
#
#   cmake -S . -B build-armhf --toolchain toolchains/arm-linux-gnueabihf.cmake \
#         -DCMAKE_SYSROOT=/path/to/armhf-root            # or multiarch: no sysroot
#
# README.md beside this file says how to get the target's libraries, how to run
# the result under qemu-arm, and what was tested.
set(VLOC_CROSS_TRIPLE arm-linux-gnueabihf)
set(VLOC_CROSS_PROCESSOR arm)
include(${CMAKE_CURRENT_LIST_DIR}/debian-cross.cmake)

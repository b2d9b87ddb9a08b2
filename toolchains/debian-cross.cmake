# Shared part of the Debian cross toolchain files (aarch64-linux-gnu.cmake,
# arm-linux-gnueabihf.cmake); they set VLOC_CROSS_TRIPLE and
# VLOC_CROSS_PROCESSOR, then include this file. See README.md beside it.
#
# As ../shared/CONVENTIONS.md asks, it sets only the system, the compilers, the
# sysroot (and pkg-config's view of it) and CMAKE_FIND_ROOT_PATH_MODE_*: never a
# compile or link flag of the project.

set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR ${VLOC_CROSS_PROCESSOR})

# Debian's cross compilers (g++-${VLOC_CROSS_TRIPLE}); the C compiler is needed
# for the C99 programs (tests/c_api, samples/c_app).
set(CMAKE_C_COMPILER ${VLOC_CROSS_TRIPLE}-gcc)
set(CMAKE_CXX_COMPILER ${VLOC_CROSS_TRIPLE}-g++)

# Where the target's libraries are. Two layouts:
#  * a sysroot: -DCMAKE_SYSROOT=DIR (or the environment variable VLOC_SYSROOT),
#    a Debian root of the target architecture such as the one
#    scripts/cross-test.sh debootstraps. The compiler gets --sysroot=DIR and
#    every find_* call looks only inside DIR.
#  * no sysroot: Debian multiarch, the target's -dev packages installed on this
#    machine (apt-get install libopencv-dev:arm64 ...) in /usr/lib/${VLOC_CROSS_TRIPLE}.
#    CMake then picks the target's libraries by CMAKE_LIBRARY_ARCHITECTURE,
#    which it reads from the cross compiler.
if(NOT CMAKE_SYSROOT AND DEFINED ENV{VLOC_SYSROOT} AND NOT "$ENV{VLOC_SYSROOT}" STREQUAL "")
  set(CMAKE_SYSROOT "$ENV{VLOC_SYSROOT}")
endif()

# Programs run on the build machine: flatc (the map schema's code generator)
# is the host's, never one of the target's.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# pkg-config (platform/ looks for libcamera, samples/ for cpp-httplib) knows
# nothing of CMake's root path: left alone it reports the host's x86-64
# packages. Point it at the target's .pc files.
if(CMAKE_SYSROOT)
  set(ENV{PKG_CONFIG_SYSROOT_DIR} "${CMAKE_SYSROOT}")
  set(ENV{PKG_CONFIG_LIBDIR}
      "${CMAKE_SYSROOT}/usr/lib/${VLOC_CROSS_TRIPLE}/pkgconfig:${CMAKE_SYSROOT}/usr/lib/pkgconfig:${CMAKE_SYSROOT}/usr/share/pkgconfig")
else()
  set(ENV{PKG_CONFIG_LIBDIR}
      "/usr/lib/${VLOC_CROSS_TRIPLE}/pkgconfig:/usr/share/pkgconfig")
endif()

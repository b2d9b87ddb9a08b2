cmake_minimum_required(VERSION 3.16)

# The version is defined once, in the public header.
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/sdk/include/vloc/vloc.h" _vloc_version_lines
     REGEX "^#define VLOC_VERSION_(MAJOR|MINOR|PATCH) [0-9]+$")
foreach(_line IN LISTS _vloc_version_lines)
  string(REGEX REPLACE "^#define VLOC_VERSION_([A-Z]+) ([0-9]+)$" "\\1;\\2" _kv "${_line}")
  list(GET _kv 0 _k)
  list(GET _kv 1 _v)
  set(_vloc_version_${_k} ${_v})
endforeach()

project(vloc
  VERSION ${_vloc_version_MAJOR}.${_vloc_version_MINOR}.${_vloc_version_PATCH}
  DESCRIPTION "On-device visual localisation SDK"
  LANGUAGES C CXX)

# As fmt does: install rules and tests default to ON only when vloc is the
# top-level project, not when another project add_subdirectory()s it.
set(_vloc_top_level OFF)
if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(_vloc_top_level ON)
endif()
option(VLOC_INSTALL "Generate the install and export rules" ${_vloc_top_level})
option(VLOC_BUILD_TESTS "Build the GoogleTest suite" ${_vloc_top_level})
option(VLOC_BUILD_TOOLS "Build vloc-map, vloc-sim, vloc-localize and vloc-eval" ON)
option(VLOC_BUILD_BENCHMARKS "Build the benchmark programs" ${VLOC_BUILD_TESTS})
option(VLOC_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)
# The embedded profile (scripts/build-embedded.sh): libvloc and c_app only, for
# a device, against a static OpenCV of four modules; objects in their own
# sections and libvloc linked with --gc-sections. No tools, tests, maps/ or
# platform/, which need the desktop's OpenCV modules and libraries.
option(VLOC_EMBEDDED "Build only libvloc and c_app, for a device" OFF)
if(VLOC_EMBEDDED)
  foreach(_vloc_off VLOC_INSTALL VLOC_BUILD_TESTS VLOC_BUILD_TOOLS VLOC_BUILD_BENCHMARKS
                    VLOC_BUILD_FUZZERS VLOC_SAMPLE_SERVER)
    set(${_vloc_off} OFF)
  endforeach()
endif()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Programs land in build/bin, libraries in build/lib.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

include(GNUInstallDirs)
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(VlocDependencies)
include(VlocModule)

# Where the code runs: sdk/ is libvloc (the device library) and the SDK's
# programs; maps/ makes maps, offline; platform/ and samples/ are the device
# side around the library.
add_subdirectory(maps/schema)
add_subdirectory(sdk)
if(NOT VLOC_EMBEDDED)
  add_subdirectory(maps)
  add_subdirectory(platform)
endif()
add_subdirectory(samples)
if(VLOC_INSTALL)
  # Install and export rules (VLOC_INSTALL): the shared and static libraries, the
  # headers, a CMake package with a version file, and a pkg-config file; plus a
  # build-tree export so that another project can use an uninstalled build
  # (find_package(vloc) with vloc_DIR=<build>).
  #
  # Two export sets, so that find_package(vloc) of the shared library needs no
  # OpenCV or zstd CMake files: vloc::vloc carries no link dependencies, while
  # vloc::vloc_static (COMPONENTS static) brings OpenCV and zstd in.
  include(CMakePackageConfigHelpers)
  set(VLOC_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/vloc)

  install(TARGETS vloc EXPORT vlocTargets
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(TARGETS vloc_static EXPORT vlocStaticTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/sdk/include/vloc
    DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h" PATTERN "*.hpp")
  install(EXPORT vlocTargets NAMESPACE vloc:: DESTINATION ${VLOC_CMAKE_DIR})
  install(EXPORT vlocStaticTargets NAMESPACE vloc:: DESTINATION ${VLOC_CMAKE_DIR})
  # vloc::platform (platform/): libvloc_platform.so and vloc/platform.hpp.
  install(TARGETS vloc_platform EXPORT vlocPlatformTargets
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(FILES ${PROJECT_SOURCE_DIR}/platform/include/vloc/platform.hpp
    DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vloc)
  install(EXPORT vlocPlatformTargets NAMESPACE vloc:: DESTINATION ${VLOC_CMAKE_DIR})

  configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/vlocConfig.cmake.in
    ${PROJECT_BINARY_DIR}/vlocConfig.cmake INSTALL_DESTINATION ${VLOC_CMAKE_DIR})
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/vlocConfigVersion.cmake
    COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/vlocConfig.cmake ${PROJECT_BINARY_DIR}/vlocConfigVersion.cmake
    DESTINATION ${VLOC_CMAKE_DIR})

  # The build tree as a package of its own: the same config file beside export
  # files that point into the build and source trees.
  export(EXPORT vlocTargets NAMESPACE vloc:: FILE ${PROJECT_BINARY_DIR}/vlocTargets.cmake)
  export(EXPORT vlocStaticTargets NAMESPACE vloc:: FILE ${PROJECT_BINARY_DIR}/vlocStaticTargets.cmake)
  export(EXPORT vlocPlatformTargets NAMESPACE vloc:: FILE ${PROJECT_BINARY_DIR}/vlocPlatformTargets.cmake)

  # pkg-config, relocatable: the prefix is found relative to the .pc file itself.
  file(RELATIVE_PATH VLOC_PC_RELATIVE_PREFIX ${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig ${CMAKE_INSTALL_PREFIX})
  string(REGEX REPLACE "/$" "" VLOC_PC_RELATIVE_PREFIX "${VLOC_PC_RELATIVE_PREFIX}")
  configure_file(${PROJECT_SOURCE_DIR}/cmake/vloc.pc.in ${PROJECT_BINARY_DIR}/vloc.pc @ONLY)
  install(FILES ${PROJECT_BINARY_DIR}/vloc.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
endif()

if(VLOC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(VLOC_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()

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
add_subdirectory(maps)
add_subdirectory(platform)
add_subdirectory(samples)
if(VLOC_INSTALL)
  include(VlocInstall)
endif()

if(VLOC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(VLOC_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()

# Third-party packages, all from Debian (scripts/setup.sh installs them).
# libvloc itself needs only core, imgproc, features2d and calib3d; the tools,
# maps/ and the tests also read image files (imgcodecs) and use flann.
if(VLOC_EMBEDDED)
  find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc features2d calib3d)
else()
  find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d flann)
endif()
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(zstd QUIET CONFIG)
if(TARGET zstd::libzstd_shared)
  set(VLOC_ZSTD_TARGET zstd::libzstd_shared)
elseif(TARGET zstd::libzstd_static)
  set(VLOC_ZSTD_TARGET zstd::libzstd_static)
else()
  find_path(ZSTD_INCLUDE_DIR zstd.h REQUIRED)
  find_library(ZSTD_LIBRARY NAMES zstd REQUIRED)
  add_library(vloc_zstd INTERFACE)
  target_include_directories(vloc_zstd INTERFACE ${ZSTD_INCLUDE_DIR})
  target_link_libraries(vloc_zstd INTERFACE ${ZSTD_LIBRARY})
  set(VLOC_ZSTD_TARGET vloc_zstd)
endif()
# FlatBuffers is used header-only; flatc generates the map accessors.
find_path(FLATBUFFERS_INCLUDE_DIR flatbuffers/flatbuffers.h REQUIRED)
find_program(FLATC_EXECUTABLE flatc REQUIRED)
# xxHash is used header-only (XXH_INLINE_ALL).
find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
find_package(Threads REQUIRED)
# The programs (sdk/tools, maps/tool, maps/sim, the benchmarks, samples):
# CLI11 for arguments, nlohmann-json for JSON in and out. Both header-only, and
# not needed for the libraries and unit tests alone (a cross build of those
# turns VLOC_BUILD_TOOLS and VLOC_BUILD_BENCHMARKS off).
if(VLOC_BUILD_TOOLS OR VLOC_BUILD_BENCHMARKS)
  find_package(CLI11 CONFIG REQUIRED)
  find_package(nlohmann_json 3 REQUIRED)
endif()

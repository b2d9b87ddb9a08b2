# libFuzzer targets (clang only), one per entry point that reads untrusted bytes.
# scripts/fuzz.sh builds and runs every target named fuzz_*, so a new target
# needs no change there; its seeds go in tests/fuzz/corpus/<target>/ (replayed
# by ctest in the plain build as well, see tests/fuzz/replay.cmake).

set(VLOC_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined)

# Code the harnesses share, instrumented for coverage like libvloc's modules:
# the offline readers and writer (not part of libvloc), the synthetic map and
# the harness helpers. A static library, as vloc_core (libvloc's objects) is:
# each fuzzer links only the objects it reaches, and libFuzzer scans the
# coverage counters of every linked object after every execution (the kapture
# reader's fuzzer ran at a third of its speed with all of libvloc linked in).
add_library(vloc_fuzz_support STATIC
  fuzz_util.cc
  fuzz_map_util.cc
  ${PROJECT_SOURCE_DIR}/maps/mapping/kapture.cc
  ${PROJECT_SOURCE_DIR}/maps/mapping/text_fields.cc
  ${PROJECT_SOURCE_DIR}/maps/mapping/trajectory_input.cc
  ${PROJECT_SOURCE_DIR}/platform/kapture_text.cc
  ${PROJECT_SOURCE_DIR}/maps/mapping/map_writer.cc
  ${PROJECT_SOURCE_DIR}/maps/mapping/kd_forest_builder.cc
  ${PROJECT_SOURCE_DIR}/maps/util/atomic_file.cc
  ${PROJECT_SOURCE_DIR}/maps/util/memory.cc
  ${PROJECT_SOURCE_DIR}/tests/support/synthetic_map.cc)
target_include_directories(vloc_fuzz_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
  ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/maps ${PROJECT_SOURCE_DIR} ${XXHASH_INCLUDE_DIR})
target_link_libraries(vloc_fuzz_support PUBLIC vloc_core
  opencv_core opencv_imgproc opencv_features2d opencv_calib3d ${VLOC_ZSTD_TARGET} Threads::Threads)
target_compile_options(vloc_fuzz_support PRIVATE -fsanitize=fuzzer-no-link,address,undefined)

# vloc_add_fuzzer(NAME SOURCES...): a libFuzzer + ASan + UBSan executable
# bin/NAME from SOURCES, linked with vloc_fuzz_support and libvloc's core.
function(vloc_add_fuzzer name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE vloc_fuzz_support)
  target_compile_options(${name} PRIVATE ${VLOC_FUZZ_FLAGS})
  target_link_options(${name} PRIVATE ${VLOC_FUZZ_FLAGS})
endfunction()

# Seed maps for fuzz_map_open and fuzz_map_blocks: make_seed_map DIR.
add_executable(make_seed_map make_seed_map.cc)
target_link_libraries(make_seed_map PRIVATE vloc_fuzz_support)
target_link_options(make_seed_map PRIVATE -fsanitize=address,undefined)

# ---- fuzz_map_open: arbitrary bytes to vloc_map_open_buffer.
vloc_add_fuzzer(fuzz_map_open fuzz_map_open.cc)

# ---- fuzz_map_blocks: mutated maps with recomputed checksums, then used
# (keypoint blocks, sections, the kd-forest, a localisation).
vloc_add_fuzzer(fuzz_map_blocks fuzz_map_blocks.cc)

# ---- fuzz_kapture: the kapture text readers (sensors, rigs, trajectories,
# records), maps/mapping/kapture.cc and platform/kapture_text.cc.
vloc_add_fuzzer(fuzz_kapture fuzz_kapture.cc)

# ---- fuzz_trajectory: the TUM and KITTI readers (vloc-map build --tum/--kitti),
# maps/mapping/trajectory_input.cc.
vloc_add_fuzzer(fuzz_trajectory fuzz_trajectory.cc)

# ---- fuzz_colmap_text: ReadColmapText (cameras.txt, images.txt).
vloc_add_fuzzer(fuzz_colmap_text fuzz_colmap_text.cc)

# ---- fuzz_localize: vloc_localize, vloc_localize_with_prior and
# vloc_tracker_push with random images, intrinsics, gravity, priors, motions.
vloc_add_fuzzer(fuzz_localize fuzz_localize.cc)

# fuzz_server_request: localize_server's request parsing (samples/localize_server/
# request.cc), alone and behind httplib's own parser (Server::process_request
# over an in-memory stream). Needs cpp-httplib (the samples find it; found here
# too when the samples are off).
if(NOT TARGET PkgConfig::HTTPLIB)
  find_package(PkgConfig QUIET)
  if(PKG_CONFIG_FOUND)
    pkg_check_modules(HTTPLIB QUIET IMPORTED_TARGET GLOBAL cpp-httplib)
  endif()
endif()
if(TARGET PkgConfig::HTTPLIB)
  add_executable(fuzz_server_request fuzz_server_request.cc
                 ${PROJECT_SOURCE_DIR}/samples/localize_server/request.cc)
  target_include_directories(fuzz_server_request PRIVATE
    ${PROJECT_SOURCE_DIR}/samples/localize_server ${PROJECT_SOURCE_DIR}/sdk/include)
  target_link_libraries(fuzz_server_request PRIVATE PkgConfig::HTTPLIB)
  target_compile_features(fuzz_server_request PRIVATE cxx_std_17)
  target_compile_options(fuzz_server_request PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_server_request PRIVATE -fsanitize=fuzzer,address,undefined)
endif()

# COLMAP binary model (cameras.bin, images.bin), the parser and its caller-side
# checks compiled here with the fuzzer's instrumentation. Seeds:
# colmap_binary_seeds.py DIR.
add_executable(fuzz_colmap_binary fuzz_colmap_binary.cc
  ${PROJECT_SOURCE_DIR}/maps/mapping/colmap_binary.cc ${PROJECT_SOURCE_DIR}/maps/mapping/kapture.cc
  ${PROJECT_SOURCE_DIR}/maps/mapping/text_fields.cc ${PROJECT_SOURCE_DIR}/platform/kapture_text.cc)
target_include_directories(fuzz_colmap_binary PRIVATE ${PROJECT_SOURCE_DIR}/maps ${PROJECT_SOURCE_DIR})
target_link_libraries(fuzz_colmap_binary PRIVATE vloc_core)
target_compile_options(fuzz_colmap_binary PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(fuzz_colmap_binary PRIVATE -fsanitize=fuzzer,address,undefined)

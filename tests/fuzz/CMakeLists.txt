# libFuzzer targets (clang only), one per entry point that reads untrusted bytes.
# The objects of libvloc itself (the list lives in sdk/src/capi).
set(_objs $<TARGET_OBJECTS:vloc_capi>)
foreach(m IN LISTS VLOC_RUNTIME_MODULES)
  list(APPEND _objs $<TARGET_OBJECTS:${m}>)
endforeach()
add_executable(fuzz_map_open fuzz_map_open.cc ${_objs})
target_link_libraries(fuzz_map_open PRIVATE vloc_capi vloc_map vloc_localize
  opencv_core opencv_imgproc opencv_features2d opencv_calib3d ${VLOC_ZSTD_TARGET})
target_compile_options(fuzz_map_open PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(fuzz_map_open PRIVATE -fsanitize=fuzzer,address,undefined)

add_executable(make_seed_map make_seed_map.cc ${PROJECT_SOURCE_DIR}/tests/support/synthetic_map.cc
  ${PROJECT_SOURCE_DIR}/maps/mapping/map_writer.cc ${PROJECT_SOURCE_DIR}/maps/mapping/kd_forest_builder.cc
  ${PROJECT_SOURCE_DIR}/maps/util/atomic_file.cc
  ${_objs})
target_include_directories(make_seed_map PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/maps
  ${XXHASH_INCLUDE_DIR})
target_link_libraries(make_seed_map PRIVATE vloc_capi vloc_map vloc_localize
  opencv_core opencv_imgproc opencv_features2d opencv_calib3d ${VLOC_ZSTD_TARGET})
target_link_options(make_seed_map PRIVATE -fsanitize=address,undefined)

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
  ${PROJECT_SOURCE_DIR}/platform/kapture_text.cc)
target_include_directories(fuzz_colmap_binary PRIVATE ${PROJECT_SOURCE_DIR}/maps ${PROJECT_SOURCE_DIR})
target_link_libraries(fuzz_colmap_binary PRIVATE vloc_core)
target_compile_options(fuzz_colmap_binary PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(fuzz_colmap_binary PRIVATE -fsanitize=fuzzer,address,undefined)

find_package(GTest REQUIRED)
include(GoogleTest)

# Where the shared real datasets live; tests skip with a message where absent.
set(VLOC_DATASETS_DIR "${PROJECT_SOURCE_DIR}/../shared/datasets" CACHE PATH
    "Folder of the shared kapture datasets")

add_library(vloc_test_support STATIC support/synthetic_map.cc)
target_include_directories(vloc_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vloc_test_support PUBLIC vloc_maps vloc_core)

# vloc_add_test(NAME SOURCES ... [LIBS ...])
function(vloc_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE vloc_test_support vloc_core ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    VLOC_DATASETS_DIR="${VLOC_DATASETS_DIR}"
    VLOC_BIN_DIR="${PROJECT_BINARY_DIR}/bin")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 1800)
endfunction()

add_subdirectory(unit)
if(VLOC_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
# Not a benchmark: whether a map holds what each query needs at its ground
# truth (README, "Maps of plain surfaces"). sim_hard_frames runs it, so it is
# built with the tests, benchmarks or not (scripts/sanitize.sh builds none).
add_executable(map_coverage bench/map_coverage.cc)
target_link_libraries(map_coverage PRIVATE vloc_maps vloc_tool_main opencv_imgcodecs)
add_subdirectory(data)
add_subdirectory(c_api)
add_subdirectory(cli)
add_subdirectory(platform)
include(${PROJECT_SOURCE_DIR}/tests/fuzz/replay.cmake)
if(TARGET vloc_python)
  add_subdirectory(python)
endif()
if(TARGET vloc_jni)
  add_subdirectory(java)
endif()

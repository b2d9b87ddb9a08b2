# The public header in plain C99, strict, linked against the shared library.
add_executable(c99_map_info c99_map_info.c)
set_target_properties(c99_map_info PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(c99_map_info PRIVATE -Wall -Wextra -Werror -pedantic)
target_link_libraries(c99_map_info PRIVATE vloc::vloc)
add_test(NAME c99_map_info
  COMMAND c99_map_info ${PROJECT_BINARY_DIR}/test_maps/virtual-gallery.vloc)
set_tests_properties(c99_map_info PROPERTIES
  FIXTURES_REQUIRED vloc_data_maps SKIP_RETURN_CODE 77)

# Install, then build a separate project against the installed package.
add_test(NAME find_package_test
  COMMAND ${PROJECT_SOURCE_DIR}/tests/package/run_package_test.sh ${PROJECT_BINARY_DIR}
          ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/test_maps/virtual-gallery.vloc)
# Every test that runs `cmake --install` on this build holds the lock
# vloc_build_install: each install rewrites the build's install_manifest.txt.
set_tests_properties(find_package_test PROPERTIES
  FIXTURES_REQUIRED vloc_data_maps SKIP_RETURN_CODE 77 TIMEOUT 600 RESOURCE_LOCK vloc_build_install)
# A sanitised build's libraries need the consumer linked with the same
# sanitizer runtime: its compilers and -fsanitize flags go to the consumers.
string(REGEX MATCHALL "-f(no-)?sanitize[-a-z]*=[^ ]+" _vloc_san_flags "${CMAKE_CXX_FLAGS}")
if(_vloc_san_flags)
  string(REPLACE ";" " " _vloc_san_flags "${_vloc_san_flags}")
  # Link-only sanitizer options (scripts/sanitize.sh: -fsanitize-link-c++-runtime for C programs).
  string(REGEX MATCHALL "-fsanitize-link-[^ ]+" _vloc_san_link "${CMAKE_EXE_LINKER_FLAGS}")
  if(_vloc_san_link)
    set(_vloc_san_link "${_vloc_san_link} -lstdc++")  # what UBSan's C++ part needs in a C link
  endif()
  set(VLOC_PACKAGE_TEST_ENVIRONMENT
    "VLOC_PACKAGE_TEST_CC=${CMAKE_C_COMPILER}" "VLOC_PACKAGE_TEST_CXX=${CMAKE_CXX_COMPILER}"
    "VLOC_PACKAGE_TEST_FLAGS=${_vloc_san_flags}"
    "VLOC_PACKAGE_TEST_LDFLAGS=${_vloc_san_flags} ${_vloc_san_link}" PARENT_SCOPE)
  set_property(TEST find_package_test APPEND PROPERTY ENVIRONMENT
    "VLOC_PACKAGE_TEST_CC=${CMAKE_C_COMPILER}" "VLOC_PACKAGE_TEST_CXX=${CMAKE_CXX_COMPILER}"
    "VLOC_PACKAGE_TEST_FLAGS=${_vloc_san_flags}"
    "VLOC_PACKAGE_TEST_LDFLAGS=${_vloc_san_flags} ${_vloc_san_link}")
endif()

# A dataset query as a binary PGM, for the API tests below (no codec in C).
set(VLOC_C_API_QUERY_JPG
  ${VLOC_DATASETS_DIR}/virtual-gallery/query/sensors/records_data/testing/gallery_light1_occlusion1/frames/rgb/camera_0/rgb_00267.jpg)
# Its intrinsics and accelerometer reading (query/sensors/sensors.txt, records_accelerometer.txt).
set(VLOC_C_API_QUERY_ARGS 1760.185 1760.185 959.5 539.5 0.107081 -9.778387 -0.736254)
add_executable(make_query_pgm make_query_pgm.cc)
target_link_libraries(make_query_pgm PRIVATE opencv_core opencv_imgcodecs)
add_test(NAME c_api_query_pgm
  COMMAND make_query_pgm ${VLOC_C_API_QUERY_JPG} ${CMAKE_CURRENT_BINARY_DIR}/query.pgm)
set_tests_properties(c_api_query_pgm PROPERTIES
  FIXTURES_SETUP vloc_c_api_query SKIP_RETURN_CODE 77)

# Callers at the 0.1 struct sizes and at larger, newer ones get the same pose.
add_executable(c99_struct_sizes c99_struct_sizes.c)
set_target_properties(c99_struct_sizes PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(c99_struct_sizes PRIVATE -Wall -Wextra -Werror -pedantic)
target_link_libraries(c99_struct_sizes PRIVATE vloc::vloc)
add_test(NAME c99_struct_sizes
  COMMAND c99_struct_sizes ${PROJECT_BINARY_DIR}/test_maps/virtual-gallery.vloc
          ${CMAKE_CURRENT_BINARY_DIR}/query.pgm ${VLOC_C_API_QUERY_ARGS})
set_tests_properties(c99_struct_sizes PROPERTIES
  FIXTURES_REQUIRED "vloc_data_maps;vloc_c_api_query" SKIP_RETURN_CODE 77)

# Every C API function against every class of bad input (the README's table).
add_executable(bad_input_table bad_input_table.c)
set_target_properties(bad_input_table PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(bad_input_table PRIVATE -Wall -Wextra -Werror -pedantic)
target_link_libraries(bad_input_table PRIVATE vloc::vloc m)
add_test(NAME bad_input_table
  COMMAND bad_input_table ${PROJECT_BINARY_DIR}/test_maps/virtual-gallery.vloc
          ${CMAKE_CURRENT_BINARY_DIR}/query.pgm ${VLOC_C_API_QUERY_ARGS} ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(bad_input_table PROPERTIES
  FIXTURES_REQUIRED "vloc_data_maps;vloc_c_api_query" SKIP_RETURN_CODE 77)

# vloc.hpp alone (and the standard library) against the shared library.
add_executable(cpp_wrapper_test cpp_wrapper_test.cc)
target_link_libraries(cpp_wrapper_test PRIVATE vloc::vloc GTest::gtest GTest::gtest_main)
# The test uses 3-argument std::hypot (C++17); vloc.hpp itself keeps to C++11,
# which the object below checks, and vloc::vloc asks for no standard.
target_compile_features(cpp_wrapper_test PRIVATE cxx_std_17)
add_library(cpp11_header_check OBJECT cpp11_header_check.cc)
set_target_properties(cpp11_header_check PROPERTIES CXX_STANDARD 11 CXX_STANDARD_REQUIRED ON
  CXX_EXTENSIONS OFF)
target_compile_options(cpp11_header_check PRIVATE -Wall -Wextra -Werror -pedantic)
target_link_libraries(cpp11_header_check PRIVATE vloc::vloc)
target_compile_definitions(cpp_wrapper_test PRIVATE
  VLOC_TEST_MAP="${PROJECT_BINARY_DIR}/test_maps/virtual-gallery.vloc"
  VLOC_TEST_QUERY_PGM="${CMAKE_CURRENT_BINARY_DIR}/query.pgm")
gtest_discover_tests(cpp_wrapper_test DISCOVERY_TIMEOUT 60
  PROPERTIES FIXTURES_REQUIRED "vloc_data_maps;vloc_c_api_query")

# The README's C example, extracted at build time, compiled as strict C99 and
# run on the query above with the accelerometer and without (NULL).
set(_readme_c ${CMAKE_CURRENT_BINARY_DIR}/readme_example.c)
add_custom_command(OUTPUT ${_readme_c}
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/extract_readme_c.sh ${PROJECT_SOURCE_DIR}/README.md ${_readme_c}
  DEPENDS ${PROJECT_SOURCE_DIR}/README.md ${CMAKE_CURRENT_SOURCE_DIR}/extract_readme_c.sh
  COMMENT "README.md: the C example")
add_executable(readme_c_example readme_example_main.c ${_readme_c})
set_target_properties(readme_c_example PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(readme_c_example PRIVATE -Wall -Wextra -Werror -pedantic)
target_link_libraries(readme_c_example PRIVATE vloc::vloc)
add_test(NAME readme_c_example
  COMMAND readme_c_example ${PROJECT_BINARY_DIR}/test_maps/virtual-gallery.vloc
          ${CMAKE_CURRENT_BINARY_DIR}/query.pgm ${VLOC_C_API_QUERY_ARGS})
set_tests_properties(readme_c_example PROPERTIES
  FIXTURES_REQUIRED "vloc_data_maps;vloc_c_api_query" SKIP_RETURN_CODE 77)

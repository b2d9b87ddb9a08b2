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
set_tests_properties(find_package_test PROPERTIES
  FIXTURES_REQUIRED vloc_data_maps SKIP_RETURN_CODE 77 TIMEOUT 600)

# The README's C example must compile as strict C99.
add_test(NAME readme_c_example
  COMMAND sh -c "sed -n '/^```c$/,/^```$/p' '${PROJECT_SOURCE_DIR}/README.md' | sed '1d;$d' > '${CMAKE_CURRENT_BINARY_DIR}/readme_example.c' && ${CMAKE_C_COMPILER} -std=c99 -Wall -Wextra -Werror -pedantic -Wno-unused-function -I'${PROJECT_SOURCE_DIR}/sdk/include' -c '${CMAKE_CURRENT_BINARY_DIR}/readme_example.c' -o '${CMAKE_CURRENT_BINARY_DIR}/readme_example.o'")

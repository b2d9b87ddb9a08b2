# A separate project that finds the INSTALLED vloc package, as an app would
# (fmt's find-package-test). Driven by run_package_test.sh.
cmake_minimum_required(VERSION 3.16)
project(vloc_package_test LANGUAGES C CXX)
find_package(vloc 0.2 REQUIRED)
add_executable(uses_shared ../c_api/c99_map_info.c)
target_link_libraries(uses_shared PRIVATE vloc::vloc)
add_executable(uses_static ../c_api/c99_map_info.c)
target_link_libraries(uses_static PRIVATE vloc::vloc_static)
set_target_properties(uses_static PROPERTIES LINKER_LANGUAGE CXX)

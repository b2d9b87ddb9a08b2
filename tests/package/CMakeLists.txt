# A separate project that finds vloc as an app would (fmt's find-package-test),
# driven by run_package_test.sh, once per VLOC_CONSUMER:
#   shared    find_package(vloc) and vloc::vloc; the driver disables
#             find_package(OpenCV) and find_package(zstd) to show the shared
#             library's package needs neither
#   static    find_package(vloc COMPONENTS static) and vloc::vloc_static
#   c-static  the same from a project whose only language is C
cmake_minimum_required(VERSION 3.16)
set(VLOC_CONSUMER shared CACHE STRING "shared, static or c-static")
if(VLOC_CONSUMER STREQUAL "c-static")
  project(vloc_package_test LANGUAGES C)
else()
  project(vloc_package_test LANGUAGES C CXX)
endif()
if(VLOC_CONSUMER STREQUAL "shared")
  find_package(vloc REQUIRED)
  set(_lib vloc::vloc)
else()
  find_package(vloc REQUIRED COMPONENTS static)
  set(_lib vloc::vloc_static)
endif()
add_executable(consumer ../c_api/c99_map_info.c)
set_target_properties(consumer PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_link_libraries(consumer PRIVATE ${_lib})

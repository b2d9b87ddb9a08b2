# The samples (README.md): capture_and_localize (C++: vloc::platform sources
# and the C API), c_app (C99: only vloc.h and the shared libvloc),
# localize_server (HTTP, cpp-httplib from Debian).
#
# They use the installed package and public headers only, so this folder (or
# one sample's folder) builds on its own:
#   cmake -S samples -B build-samples -DCMAKE_PREFIX_PATH=/path/to/vloc/prefix
# In the vloc tree (add_subdirectory) vloc::vloc and vloc::platform are the
# ALIAS targets of the libraries being built.
cmake_minimum_required(VERSION 3.16)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(vloc_samples LANGUAGES C CXX)
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
endif()

option(VLOC_BUILD_SAMPLES "Build the samples" ON)
if(NOT VLOC_BUILD_SAMPLES)
  return()
endif()

if(NOT TARGET vloc::vloc)
  find_package(vloc REQUIRED)
endif()
find_package(Threads REQUIRED)
# Header-only, from Debian (libcli11-dev, nlohmann-json3-dev).
find_package(CLI11 CONFIG QUIET)
find_package(nlohmann_json 3 CONFIG QUIET)
set(_vloc_cpp_samples ON)
if(NOT TARGET CLI11::CLI11 OR NOT TARGET nlohmann_json::nlohmann_json)
  message(STATUS "vloc samples: capture_and_localize and localize_server need CLI11 and "
                 "nlohmann-json (apt-get install libcli11-dev nlohmann-json3-dev); skipped")
  set(_vloc_cpp_samples OFF)
endif()

function(vloc_sample_warnings target)
  target_compile_options(${target} PRIVATE
    $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wno-unused-parameter>)
endfunction()

# c_app: strict C99 against the shared library, as an application links it.
add_executable(c_app c_app/c_app.c c_app/pnm.c)
set_target_properties(c_app PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(c_app PRIVATE -Wall -Wextra -Werror -pedantic)
target_link_libraries(c_app PRIVATE vloc::vloc)

# capture_and_localize: whichever sources libvloc_platform was built with; it
# opens them by URI, so it names none.
if(_vloc_cpp_samples AND TARGET vloc::platform)
  add_executable(capture_and_localize capture_and_localize/capture_and_localize.cc)
  target_link_libraries(capture_and_localize PRIVATE vloc::platform vloc::vloc CLI11::CLI11
                        nlohmann_json::nlohmann_json Threads::Threads)
  target_compile_features(capture_and_localize PRIVATE cxx_std_17)
  vloc_sample_warnings(capture_and_localize)
endif()

# localize_server: needs cpp-httplib (Debian libcpp-httplib-dev), which Debian
# builds as a library: its pkg-config file gives the defines its ABI needs.
# OpenCV decodes the JPEG and PNG bodies.
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(HTTPLIB QUIET IMPORTED_TARGET GLOBAL cpp-httplib)
endif()
set(_vloc_server_default OFF)
if(HTTPLIB_FOUND AND _vloc_cpp_samples)
  set(_vloc_server_default ON)
endif()
option(VLOC_SAMPLE_SERVER "Build localize_server (needs cpp-httplib, CLI11, nlohmann-json)"
       ${_vloc_server_default})
if(VLOC_SAMPLE_SERVER)
  if(NOT HTTPLIB_FOUND OR NOT _vloc_cpp_samples)
    message(FATAL_ERROR "VLOC_SAMPLE_SERVER is ON but pkg-config does not find cpp-httplib, or "
                        "CLI11 / nlohmann-json are missing (apt-get install libcpp-httplib-dev "
                        "libcli11-dev nlohmann-json3-dev)")
  endif()
  find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs)
  # OpenSSL (Debian libssl-dev) for HTTPS: the server runs TLS on its own
  # connection loop (localize_server/tls.h says why).
  find_package(OpenSSL 1.1.1 REQUIRED)
  add_executable(localize_server localize_server/localize_server.cc localize_server/request.cc
                 localize_server/tls.cc)
  target_link_libraries(localize_server PRIVATE vloc::vloc opencv_core opencv_imgcodecs
                        PkgConfig::HTTPLIB CLI11::CLI11 nlohmann_json::nlohmann_json
                        OpenSSL::SSL OpenSSL::Crypto Threads::Threads)
  # libexif (Debian libexif-dev): intrinsics from the EXIF focal length when a
  # request gives none.
  if(NOT TARGET PkgConfig::LIBEXIF)
    pkg_check_modules(LIBEXIF REQUIRED IMPORTED_TARGET libexif)
  endif()
  target_link_libraries(localize_server PRIVATE PkgConfig::LIBEXIF)
  target_compile_features(localize_server PRIVATE cxx_std_17)
  vloc_sample_warnings(localize_server)
endif()

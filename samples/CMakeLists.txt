# The samples (README.md): capture_and_localize (C++, platform/ sources and the
# C API), c_app (C99, only vloc.h and the shared libvloc), localize_server
# (HTTP, cpp-httplib from Debian).
option(VLOC_BUILD_SAMPLES "Build the samples" ON)
if(NOT VLOC_BUILD_SAMPLES)
  return()
endif()

# capture_and_localize: every platform backend this build has.
add_executable(capture_and_localize capture_and_localize/capture_and_localize.cc)
target_link_libraries(capture_and_localize PRIVATE vloc_platform vloc_tooling vloc_core)
foreach(_b files v4l2 libcamera imu)
  if(TARGET vloc_platform_${_b})
    string(TOUPPER ${_b} _B)
    target_link_libraries(capture_and_localize PRIVATE vloc_platform_${_b})
    target_compile_definitions(capture_and_localize PRIVATE VLOC_HAVE_PLATFORM_${_B})
  endif()
endforeach()
target_compile_options(capture_and_localize PRIVATE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wno-unused-parameter>)

# c_app: strict C99 against the shared library, as an application links it.
add_executable(c_app c_app/c_app.c c_app/pnm.c)
set_target_properties(c_app PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(c_app PRIVATE -Wall -Wextra -Werror -pedantic)
target_link_libraries(c_app PRIVATE vloc::vloc)

# localize_server: needs cpp-httplib (Debian libcpp-httplib-dev), which Debian
# builds as a library: its pkg-config file gives the defines its ABI needs.
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(HTTPLIB QUIET IMPORTED_TARGET GLOBAL cpp-httplib)
endif()
set(_vloc_server_default OFF)
if(HTTPLIB_FOUND)
  set(_vloc_server_default ON)
endif()
option(VLOC_SAMPLE_SERVER "Build localize_server (needs cpp-httplib)" ${_vloc_server_default})
if(VLOC_SAMPLE_SERVER)
  if(NOT HTTPLIB_FOUND)
    message(FATAL_ERROR "VLOC_SAMPLE_SERVER is ON but pkg-config does not find cpp-httplib "
                        "(apt-get install libcpp-httplib-dev)")
  endif()
  add_executable(localize_server localize_server/localize_server.cc)
  target_link_libraries(localize_server PRIVATE vloc_tooling vloc_core opencv_imgcodecs
                        PkgConfig::HTTPLIB Threads::Threads)
  target_compile_options(localize_server PRIVATE
    $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wno-unused-parameter>)
endif()

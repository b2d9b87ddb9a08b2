# Capture and IMU adapters (README.md). The core (capture.h: FrameSource; imu.h:
# ImuSource and frame/gravity pairing) is always built; each backend is its own
# static library behind a VLOC_PLATFORM_* option, ON where it can be built.
option(VLOC_PLATFORM_FILES "Frame source: image folders, kapture query folders, video files" ON)

set(_vloc_v4l2_default OFF)
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  include(CheckIncludeFile)
  check_include_file(linux/videodev2.h VLOC_HAVE_LINUX_VIDEODEV2_H)
  if(VLOC_HAVE_LINUX_VIDEODEV2_H)
    set(_vloc_v4l2_default ON)
  endif()
endif()
option(VLOC_PLATFORM_V4L2 "Frame source: Video4Linux2 devices (Linux)" ${_vloc_v4l2_default})

set(_vloc_libcamera_default OFF)
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(LIBCAMERA QUIET IMPORTED_TARGET GLOBAL libcamera)
  if(LIBCAMERA_FOUND)
    set(_vloc_libcamera_default ON)
  endif()
endif()
option(VLOC_PLATFORM_LIBCAMERA "Frame source: libcamera (default ON when pkg-config finds it)"
       ${_vloc_libcamera_default})

option(VLOC_PLATFORM_IMU "IMU sources: Linux IIO accelerometer, kapture replay (POSIX)" ${UNIX})

# vloc_platform_library(NAME SOURCES ... [LIBS ...])
function(vloc_platform_library name)
  cmake_parse_arguments(P "" "" "SOURCES;LIBS" ${ARGN})
  add_library(${name} STATIC ${P_SOURCES})
  target_compile_features(${name} PUBLIC cxx_std_17)
  target_compile_options(${name} PRIVATE
    $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wno-unused-parameter>)
  target_link_libraries(${name} PUBLIC ${P_LIBS})
endfunction()

# Core: interfaces and pairing. Uses only headers of the SDK (vloc/vloc.h,
# common/status.h); includes are rooted at the source root ("platform/...").
vloc_platform_library(vloc_platform SOURCES capture.cc imu.cc LIBS Eigen3::Eigen Threads::Threads)
target_include_directories(vloc_platform PUBLIC
  ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/sdk/include ${PROJECT_SOURCE_DIR}/sdk/src)

if(VLOC_PLATFORM_FILES)
  add_subdirectory(files)
endif()
if(VLOC_PLATFORM_V4L2)
  add_subdirectory(v4l2)
endif()
if(VLOC_PLATFORM_LIBCAMERA)
  if(NOT LIBCAMERA_FOUND)
    message(FATAL_ERROR "VLOC_PLATFORM_LIBCAMERA is ON but pkg-config does not find libcamera "
                        "(apt-get install libcamera-dev)")
  endif()
  add_subdirectory(libcamera)
endif()
if(VLOC_PLATFORM_IMU)
  add_subdirectory(imu)
endif()

set(_vloc_backends "")
foreach(_b files v4l2 libcamera imu)
  if(TARGET vloc_platform_${_b})
    list(APPEND _vloc_backends ${_b})
  endif()
endforeach()
message(STATUS "vloc platform backends: ${_vloc_backends}")

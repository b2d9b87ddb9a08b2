# vloc::platform (README.md): one library, libvloc_platform.so, with a public
# header (include/vloc/platform.hpp) that stands on the C API alone. The core
# (core.cc, registry.cc) names no backend: each backend's file registers its
# URI scheme with a registrar object, and is compiled in behind a
# VLOC_PLATFORM_* option, ON where it can be built.
#
# The objects are built once, as an OBJECT library, so that the registrars
# survive linking whatever links them: the shared library holds them all, and
# the platform tests link the objects themselves to reach the backends'
# private headers. (From a static archive the linker would drop a backend's
# object, registrar and all, since nothing refers to it; that is why there is
# no libvloc_platform.a. Link the objects, or an archive with --whole-archive.)
option(VLOC_PLATFORM_FILES "Frame sources files: and kapture: (image folders, kapture, video files)" ON)

set(_vloc_v4l2_default OFF)
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  include(CheckIncludeFile)
  check_include_file(linux/videodev2.h VLOC_HAVE_LINUX_VIDEODEV2_H)
  if(VLOC_HAVE_LINUX_VIDEODEV2_H)
    set(_vloc_v4l2_default ON)
  endif()
endif()
option(VLOC_PLATFORM_V4L2 "Frame source v4l2: Video4Linux2 devices (Linux)" ${_vloc_v4l2_default})

set(_vloc_libcamera_default OFF)
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(LIBCAMERA QUIET IMPORTED_TARGET GLOBAL libcamera)
  if(LIBCAMERA_FOUND)
    set(_vloc_libcamera_default ON)
  endif()
endif()
option(VLOC_PLATFORM_LIBCAMERA "Frame source libcamera: (default ON when pkg-config finds it)"
       ${_vloc_libcamera_default})

option(VLOC_PLATFORM_IMU "IMU sources iio: (Linux IIO) and kapture: (replay) (POSIX)" ${UNIX})

set(_sources core.cc registry.cc kapture_text.cc)
set(_deps Threads::Threads)
set(_backends "")
if(VLOC_PLATFORM_FILES OR VLOC_PLATFORM_V4L2 OR VLOC_PLATFORM_LIBCAMERA)
  find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio)
endif()
if(VLOC_PLATFORM_FILES)
  # Image folders, kapture query folders (kapture_text.cc) and video files
  # (OpenCV videoio).
  list(APPEND _sources files/files_source.cc)
  list(APPEND _deps opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio)
  list(APPEND _backends files kapture)
endif()
if(VLOC_PLATFORM_V4L2)
  # Video4Linux2 through its ioctls; OpenCV only to decode MJPEG.
  list(APPEND _sources v4l2/v4l2_source.cc)
  list(APPEND _deps opencv_core opencv_imgcodecs)
  list(APPEND _backends v4l2)
endif()
if(VLOC_PLATFORM_LIBCAMERA)
  if(NOT LIBCAMERA_FOUND)
    message(FATAL_ERROR "VLOC_PLATFORM_LIBCAMERA is ON but pkg-config does not find libcamera "
                        "(apt-get install libcamera-dev)")
  endif()
  # libcamera's C++ API (pkg-config libcamera); OpenCV only to decode MJPEG.
  list(APPEND _sources libcamera/libcamera_source.cc)
  list(APPEND _deps PkgConfig::LIBCAMERA opencv_core opencv_imgcodecs)
  list(APPEND _backends libcamera)
endif()
if(VLOC_PLATFORM_IMU)
  # Linux IIO accelerometer (sysfs and the buffered character device; Eigen,
  # header-only, for its axis arithmetic) and kapture records_accelerometer.txt.
  list(APPEND _sources imu/iio_accelerometer.cc imu/kapture_imu.cc)
  list(APPEND _deps Eigen3::Eigen)
  list(APPEND _backends iio kapture-imu)
endif()
list(REMOVE_DUPLICATES _deps)

add_library(vloc_platform_objects OBJECT ${_sources})
target_compile_features(vloc_platform_objects PUBLIC cxx_std_17)
set_target_properties(vloc_platform_objects PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
# Private headers are included as "platform/..." from the source root; the
# public one as "vloc/platform.hpp". Only vloc.h's types are used, no vloc_
# function, so the objects need the header, not the library.
target_include_directories(vloc_platform_objects PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/sdk/include>)
target_compile_options(vloc_platform_objects PRIVATE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wno-unused-parameter>)
target_link_libraries(vloc_platform_objects PUBLIC ${_deps})

add_library(vloc_platform SHARED $<TARGET_OBJECTS:vloc_platform_objects>)
add_library(vloc::platform ALIAS vloc_platform)
target_compile_features(vloc_platform PUBLIC cxx_std_17)
target_include_directories(vloc_platform PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(vloc_platform PUBLIC vloc PRIVATE ${_deps})
set_target_properties(vloc_platform PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  EXPORT_NAME platform)
message(STATUS "vloc platform backends: ${_backends}")


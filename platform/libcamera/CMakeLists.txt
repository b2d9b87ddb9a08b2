# libcamera's C++ API (pkg-config libcamera); OpenCV only to decode MJPEG.
vloc_platform_library(vloc_platform_libcamera SOURCES libcamera_source.cc
  LIBS vloc_platform PkgConfig::LIBCAMERA opencv_core opencv_imgcodecs)

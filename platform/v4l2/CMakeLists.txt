# Video4Linux2 through its ioctls; OpenCV only to decode MJPEG.
vloc_platform_library(vloc_platform_v4l2 SOURCES v4l2_source.cc
  LIBS vloc_platform opencv_core opencv_imgcodecs)

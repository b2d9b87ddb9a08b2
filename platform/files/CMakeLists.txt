# Image folders, kapture query folders (through the SDK's kapture reader) and
# video files (OpenCV videoio).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio)
vloc_platform_library(vloc_platform_files SOURCES files_source.cc
  LIBS vloc_platform vloc_maps opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio)

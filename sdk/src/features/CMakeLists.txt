vloc_add_module(vloc_features
  SOURCES descriptor_codec.cc sift.cc vloc_sift.cc image_convert.cc
  PUBLIC vloc_common opencv_core opencv_imgproc opencv_features2d)

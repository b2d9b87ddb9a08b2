vloc_add_module(vloc_localize
  SOURCES localizer.cc
  PUBLIC vloc_map vloc_confidence vloc_features vloc_index vloc_geometry
         opencv_core opencv_imgproc opencv_features2d opencv_calib3d)

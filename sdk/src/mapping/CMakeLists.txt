vloc_add_module(vloc_mapping
  SOURCES kapture.cc map_builder.cc
  PUBLIC vloc_common vloc_map vloc_features vloc_index vloc_geometry
         opencv_core opencv_imgproc opencv_imgcodecs opencv_features2d opencv_calib3d)

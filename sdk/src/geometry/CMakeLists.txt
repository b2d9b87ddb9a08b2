vloc_add_module(vloc_geometry
  SOURCES p3p.cc up2p.cc absolute_pose.cc
          gravity.cc vanishing.cc yaw_from_vp.cc translation_known_rotation.cc
  PUBLIC vloc_common vloc_features opencv_imgproc opencv_core)

vloc_add_module(vloc_geometry
  SOURCES triangulation.cc p3p.cc up2p.cc absolute_pose.cc
  PUBLIC vloc_common)

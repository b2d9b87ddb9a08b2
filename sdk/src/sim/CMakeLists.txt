# vloc-sim's synthetic mall: world, textures, renderer, dataset writer.
vloc_add_module(vloc_sim
  SOURCES texture.cc mall.cc render.cc sim.cc
  PUBLIC vloc_common opencv_core opencv_imgproc opencv_imgcodecs)

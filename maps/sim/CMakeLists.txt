# vloc-sim's synthetic mall: world, textures, renderer, dataset writer.
vloc_add_offline_library(vloc_sim
  SOURCES texture.cc mall.cc render.cc sim.cc
  PUBLIC vloc_maps vloc_core opencv_core opencv_imgproc opencv_imgcodecs)
if(VLOC_BUILD_TOOLS)
  add_executable(vloc-sim vloc_sim.cc)
  target_link_libraries(vloc-sim PRIVATE vloc_sim vloc_tool_main)
endif()

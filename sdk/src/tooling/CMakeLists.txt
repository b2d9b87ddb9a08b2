# Helpers for the command-line tools only; not part of libvloc.
add_library(vloc_tooling STATIC api_glue.cc args.cc calibrate.cc map_plot.cc match_overlay.cc)
target_compile_features(vloc_tooling PUBLIC cxx_std_17)
target_include_directories(vloc_tooling PUBLIC ${PROJECT_SOURCE_DIR}/sdk/src)
target_link_libraries(vloc_tooling PUBLIC vloc_core opencv_core opencv_imgproc opencv_imgcodecs)

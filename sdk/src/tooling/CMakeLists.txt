# Transitional: the hand-written argument parser, until the last programs that
# use it (samples, benchmarks) move to CLI11. Not part of libvloc.
add_library(vloc_tooling STATIC args.cc)
target_compile_features(vloc_tooling PUBLIC cxx_std_17)
target_include_directories(vloc_tooling PUBLIC ${PROJECT_SOURCE_DIR}/sdk/src)
target_link_libraries(vloc_tooling PUBLIC vloc_maps)

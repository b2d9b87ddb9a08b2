vloc_add_module(vloc_common
  SOURCES atomic_file.cc hash.cc mapped_file.cc pose.cc progress.cc
  PUBLIC Eigen3::Eigen Threads::Threads)
target_include_directories(vloc_common PRIVATE ${XXHASH_INCLUDE_DIR})

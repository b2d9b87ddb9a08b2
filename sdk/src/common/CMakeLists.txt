vloc_add_module(vloc_common
  SOURCES block_checks.cc hash.cc mapped_file.cc pose.cc
  PUBLIC Eigen3::Eigen Threads::Threads)
target_include_directories(vloc_common PRIVATE ${XXHASH_INCLUDE_DIR})

vloc_add_module(vloc_confidence SOURCES confidence.cc PUBLIC Eigen3::Eigen)

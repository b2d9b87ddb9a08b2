vloc_add_module(vloc_index SOURCES kd_forest.cc PUBLIC vloc_common)

vloc_add_test(kapture_test SOURCES kapture_test.cc)
vloc_add_test(kd_forest_test SOURCES kd_forest_test.cc)
vloc_add_test(geometry_test SOURCES geometry_test.cc)
vloc_add_test(map_test SOURCES map_test.cc)

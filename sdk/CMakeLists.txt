# libvloc: the modules that run on the device, one folder each, and the C API.
add_subdirectory(src/common)
add_subdirectory(src/map)
add_subdirectory(src/features)
add_subdirectory(src/index)
add_subdirectory(src/geometry)
add_subdirectory(src/confidence)
add_subdirectory(src/localize)
add_subdirectory(src/capi)
# The programs' side: vloc-localize, vloc-eval and their shared main helper.
if(NOT VLOC_EMBEDDED)
  add_subdirectory(tools)
endif()
# Java (JNI) and Python (pybind11) bindings over the C API.
add_subdirectory(bindings)

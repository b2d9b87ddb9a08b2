# vloc_core: every module's objects in one internal static library, for the
# tools and the tests, which use the C++ internals as well as the C API.
set(_objects)
foreach(m IN LISTS VLOC_MODULES)
  list(APPEND _objects $<TARGET_OBJECTS:${m}>)
endforeach()
vloc_add_module(vloc_capi SOURCES vloc.cc PUBLIC vloc_localize vloc_map)
target_compile_definitions(vloc_capi PRIVATE VLOC_SHARED_BUILD)

set(_third_party opencv_core opencv_imgproc opencv_imgcodecs opencv_features2d opencv_calib3d
    opencv_flann ${VLOC_ZSTD_TARGET} Threads::Threads)

add_library(vloc_core STATIC ${_objects} $<TARGET_OBJECTS:vloc_capi>)
target_link_libraries(vloc_core PUBLIC ${VLOC_MODULES} vloc_capi ${_third_party})

# The public libraries: C API only; everything else hidden.
add_library(vloc SHARED $<TARGET_OBJECTS:vloc_capi> ${_objects})
add_library(vloc_static STATIC $<TARGET_OBJECTS:vloc_capi> ${_objects})
foreach(t vloc vloc_static)
  target_include_directories(${t} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/sdk/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  set_target_properties(${t} PROPERTIES OUTPUT_NAME vloc)
endforeach()
target_link_libraries(vloc PRIVATE ${_third_party})
target_link_libraries(vloc_static INTERFACE
  $<BUILD_INTERFACE:${_third_party}>)
set_target_properties(vloc PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
add_library(vloc::vloc ALIAS vloc)
add_library(vloc::vloc_static ALIAS vloc_static)

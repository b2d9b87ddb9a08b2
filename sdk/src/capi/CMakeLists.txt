# vloc_core: libvloc's objects, C API included, as one internal static library
# for the offline tools (maps/, sdk/tools) and the tests, which use the C++
# internals as well as the C API.
set(_all_objects)
foreach(m IN LISTS VLOC_MODULES)
  list(APPEND _all_objects $<TARGET_OBJECTS:${m}>)
endforeach()
vloc_add_module(vloc_capi SOURCES vloc.cc translate.cc PUBLIC vloc_localize vloc_map)
target_compile_definitions(vloc_capi PRIVATE VLOC_SHARED_BUILD)

add_library(vloc_core STATIC ${_all_objects} $<TARGET_OBJECTS:vloc_capi>)
target_link_libraries(vloc_core PUBLIC ${VLOC_MODULES} vloc_capi
  opencv_core opencv_imgproc opencv_features2d opencv_calib3d
  ${VLOC_ZSTD_TARGET} Threads::Threads)

# The public libraries hold only what the C API runs on the device: no map
# builder, no simulator, no image codecs (the app hands over pixels), so an
# embedded image needs just OpenCV's core, imgproc, features2d and calib3d.
set(VLOC_RUNTIME_MODULES vloc_common vloc_map vloc_features vloc_index vloc_geometry
    vloc_confidence vloc_localize CACHE INTERNAL "the modules libvloc is made of")
set(_objects)
foreach(m IN LISTS VLOC_RUNTIME_MODULES)
  list(APPEND _objects $<TARGET_OBJECTS:${m}>)
endforeach()
set(_third_party opencv_core opencv_imgproc opencv_features2d opencv_calib3d
    ${VLOC_ZSTD_TARGET} Threads::Threads)
add_library(vloc SHARED $<TARGET_OBJECTS:vloc_capi> ${_objects})
add_library(vloc_static STATIC $<TARGET_OBJECTS:vloc_capi> ${_objects})
foreach(t vloc vloc_static)
  target_include_directories(${t} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/sdk/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  set_target_properties(${t} PROPERTIES OUTPUT_NAME vloc)
endforeach()
target_link_libraries(vloc PRIVATE ${_third_party})
target_link_libraries(vloc_static INTERFACE ${_third_party})
# A C program that links the static library links with the C compiler, which
# does not add the C++ runtime libvloc.a needs (libstdc++ as GCC and Debian's
# clang use it).
target_link_libraries(vloc_static INTERFACE $<$<LINK_LANGUAGE:C>:stdc++ m>)
set_target_properties(vloc PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/vloc.map)
if(CMAKE_SYSTEM_NAME STREQUAL "Linux" OR CMAKE_SYSTEM_NAME STREQUAL "Android")
  target_link_options(vloc PRIVATE "LINKER:--version-script=${CMAKE_CURRENT_SOURCE_DIR}/vloc.map")
endif()
if(VLOC_EMBEDDED)
  # Keep only the sections the exported C API reaches, OpenCV's and zstd's
  # included, and export nothing of the static archives.
  target_link_options(vloc PRIVATE LINKER:--gc-sections LINKER:--exclude-libs,ALL)
endif()
add_library(vloc::vloc ALIAS vloc)
add_library(vloc::vloc_static ALIAS vloc_static)


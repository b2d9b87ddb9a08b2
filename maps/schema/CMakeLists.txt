# Generates the map accessors from the schema: generated/map/vloc_map_generated.h
set(_out_dir ${PROJECT_BINARY_DIR}/generated/map)
set(_out ${_out_dir}/vloc_map_generated.h)
add_custom_command(
  OUTPUT ${_out}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_out_dir}
  COMMAND ${FLATC_EXECUTABLE} --cpp --gen-mutable --scoped-enums -o ${_out_dir}
          ${CMAKE_CURRENT_SOURCE_DIR}/vloc_map.fbs
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/vloc_map.fbs
  COMMENT "flatc: map schema")
add_custom_target(vloc_schema_gen DEPENDS ${_out})
add_library(vloc_schema INTERFACE)
add_dependencies(vloc_schema vloc_schema_gen)
target_include_directories(vloc_schema INTERFACE
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>
  $<BUILD_INTERFACE:${FLATBUFFERS_INCLUDE_DIR}>)

# vloc_add_module(NAME SOURCES ... [PUBLIC deps...] [PRIVATE deps...])
#
# Each folder under sdk/src/ is one module: an OBJECT library, so the same object
# files make both libvloc.so and libvloc.a without compiling twice. (COLMAP uses
# static libraries per folder; objects serve the same layering here.) Usage
# requirements flow through target_link_libraries as usual.
set(VLOC_MODULES "" CACHE INTERNAL "")
function(vloc_add_module name)
  cmake_parse_arguments(M "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(${name} OBJECT ${M_SOURCES})
  target_compile_features(${name} PUBLIC cxx_std_17)
  set_target_properties(${name} PROPERTIES
    POSITION_INDEPENDENT_CODE ON
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
  target_include_directories(${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/sdk/include>
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/sdk/src>
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>)
  target_compile_options(${name} PRIVATE
    $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wno-unused-parameter>)
  target_link_libraries(${name} PUBLIC ${M_PUBLIC} PRIVATE ${M_PRIVATE})
  if(VLOC_EMBEDDED)
    # One section per function and object, so that --gc-sections drops what
    # the C API never reaches (the map writer's half of a codec, say).
    target_compile_options(${name} PRIVATE -ffunction-sections -fdata-sections)
  endif()
  if(VLOC_BUILD_FUZZERS)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
    # The numeric modules keep edge coverage but not libFuzzer's comparison
    # tracing: a hook on every compare in SIFT's and the kd-forest's inner
    # loops took 60% of fuzz_localize's time and guides nothing (no input
    # bytes are compared there). The parsers (map, capi, common) keep it.
    if(name MATCHES "^vloc_(features|index|geometry|localize)$")
      target_compile_options(${name} PRIVATE -fno-sanitize-coverage=trace-cmp)
    endif()
  endif()
  set(VLOC_MODULES ${VLOC_MODULES} ${name} CACHE INTERNAL "")
endfunction()

# vloc_add_offline_library(NAME SOURCES ... [PUBLIC deps...] [PRIVATE deps...])
#
# A static library of the offline side (maps/: map making, plots, the synthetic
# mall; sdk/tools: the programs' helpers). Never part of libvloc; includes are
# rooted at maps/ as well as at sdk/src/.
function(vloc_add_offline_library name)
  cmake_parse_arguments(M "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(${name} STATIC ${M_SOURCES})
  target_compile_features(${name} PUBLIC cxx_std_17)
  target_include_directories(${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/maps>
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/sdk/tools>)
  target_compile_options(${name} PRIVATE
    $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wno-unused-parameter>)
  target_link_libraries(${name} PUBLIC ${M_PUBLIC} PRIVATE ${M_PRIVATE})
endfunction()

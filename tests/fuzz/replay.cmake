# Every fuzz target's committed corpus (tests/fuzz/corpus/<target>/: seeds and
# each crash the fuzzers found) replayed as a ctest test, fuzz_replay.<target>,
# in the plain build and under scripts/sanitize.sh address, with the harness
# linked to replay_main.cc instead of libFuzzer. Included from tests/.
set(_fuzz ${PROJECT_SOURCE_DIR}/tests/fuzz)
# FuzzedDataProvider.h is header-only and ships with clang; a gcc build takes it
# from there by its full path (clang's include folder itself would shadow gcc's
# own headers).
file(GLOB VLOC_FUZZED_DATA_PROVIDER_H /usr/lib/llvm-*/lib/clang/*/include/fuzzer/FuzzedDataProvider.h)
list(SORT VLOC_FUZZED_DATA_PROVIDER_H)
list(LENGTH VLOC_FUZZED_DATA_PROVIDER_H _n)
if(_n GREATER 0)
  list(GET VLOC_FUZZED_DATA_PROVIDER_H -1 VLOC_FUZZED_DATA_PROVIDER_H)
endif()

# vloc_add_fuzz_replay(TARGET SOURCES...)
function(vloc_add_fuzz_replay target)
  if(NOT IS_DIRECTORY ${_fuzz}/corpus/${target})
    return()
  endif()
  add_executable(replay_${target} ${ARGN} ${_fuzz}/replay_main.cc ${_fuzz}/fuzz_util.cc
    ${_fuzz}/fuzz_map_util.cc)
  target_include_directories(replay_${target} PRIVATE ${_fuzz} ${PROJECT_SOURCE_DIR})
  if(VLOC_FUZZED_DATA_PROVIDER_H)
    target_compile_definitions(replay_${target} PRIVATE
      VLOC_FUZZED_DATA_PROVIDER_H="${VLOC_FUZZED_DATA_PROVIDER_H}")
  endif()
  target_link_libraries(replay_${target} PRIVATE vloc_test_support vloc_maps vloc_core)
  add_test(NAME fuzz_replay.${target} COMMAND replay_${target} ${_fuzz}/corpus/${target})
endfunction()

vloc_add_fuzz_replay(fuzz_map_open ${_fuzz}/fuzz_map_open.cc)
vloc_add_fuzz_replay(fuzz_map_blocks ${_fuzz}/fuzz_map_blocks.cc)
vloc_add_fuzz_replay(fuzz_kapture ${_fuzz}/fuzz_kapture.cc)
vloc_add_fuzz_replay(fuzz_colmap_text ${_fuzz}/fuzz_colmap_text.cc)
if(VLOC_FUZZED_DATA_PROVIDER_H)
  vloc_add_fuzz_replay(fuzz_localize ${_fuzz}/fuzz_localize.cc)
endif()
# The server's request parser, where the server is built (it needs cpp-httplib).
if(TARGET localize_server AND TARGET PkgConfig::HTTPLIB)
  vloc_add_fuzz_replay(fuzz_server_request ${_fuzz}/fuzz_server_request.cc
                       ${PROJECT_SOURCE_DIR}/samples/localize_server/request.cc)
  if(TARGET replay_fuzz_server_request)
    target_include_directories(replay_fuzz_server_request PRIVATE
                               ${PROJECT_SOURCE_DIR}/samples/localize_server)
    target_link_libraries(replay_fuzz_server_request PRIVATE PkgConfig::HTTPLIB)
    target_compile_features(replay_fuzz_server_request PRIVATE cxx_std_17)
  endif()
endif()

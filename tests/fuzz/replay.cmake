# Every fuzz target's committed corpus (tests/fuzz/corpus/<target>/: seeds and
# each crash the fuzzers found) replayed as a ctest test, fuzz_replay.<target>,
# in the plain build and under scripts/sanitize.sh address, with the harness
# linked to replay_main.cc instead of libFuzzer. Included from tests/.
set(_fuzz ${PROJECT_SOURCE_DIR}/tests/fuzz)
# FuzzedDataProvider.h is header-only and ships with clang; a gcc build finds it there.
find_path(VLOC_FUZZED_DATA_PROVIDER_DIR fuzzer/FuzzedDataProvider.h
  PATHS /usr/lib/llvm-19/lib/clang/19/include /usr/lib/llvm-18/lib/clang/18/include
        /usr/lib/llvm-17/lib/clang/17/include /usr/lib/llvm-16/lib/clang/16/include
        /usr/lib/llvm-15/lib/clang/15.0.7/include /usr/lib/llvm-15/lib/clang/15.0.6/include
        /usr/lib/llvm-14/lib/clang/14.0.6/include)

# vloc_add_fuzz_replay(TARGET SOURCES...)
function(vloc_add_fuzz_replay target)
  if(NOT IS_DIRECTORY ${_fuzz}/corpus/${target})
    return()
  endif()
  add_executable(replay_${target} ${ARGN} ${_fuzz}/replay_main.cc ${_fuzz}/fuzz_util.cc)
  target_include_directories(replay_${target} PRIVATE ${_fuzz} ${PROJECT_SOURCE_DIR})
  if(VLOC_FUZZED_DATA_PROVIDER_DIR)
    target_include_directories(replay_${target} SYSTEM PRIVATE ${VLOC_FUZZED_DATA_PROVIDER_DIR})
  endif()
  target_link_libraries(replay_${target} PRIVATE vloc_test_support vloc_maps vloc_core)
  add_test(NAME fuzz_replay.${target} COMMAND replay_${target} ${_fuzz}/corpus/${target})
endfunction()

vloc_add_fuzz_replay(fuzz_map_open ${_fuzz}/fuzz_map_open.cc)
vloc_add_fuzz_replay(fuzz_map_blocks ${_fuzz}/fuzz_map_blocks.cc)
vloc_add_fuzz_replay(fuzz_kapture ${_fuzz}/fuzz_kapture.cc)
vloc_add_fuzz_replay(fuzz_colmap_text ${_fuzz}/fuzz_colmap_text.cc)
if(VLOC_FUZZED_DATA_PROVIDER_DIR)
  vloc_add_fuzz_replay(fuzz_localize ${_fuzz}/fuzz_localize.cc)
endif()

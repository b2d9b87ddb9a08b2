# The SDK's command-line front ends and the one helper every program's main
# uses (tool_main.h: CLI11, --version, exit codes 0/1/2).
if(NOT TARGET CLI11::CLI11)
  return()  # neither the tools nor the benchmarks are built
endif()
vloc_add_offline_library(vloc_tool_main SOURCES tool_main.cc
  PUBLIC vloc_core CLI11::CLI11 nlohmann_json::nlohmann_json)

if(VLOC_BUILD_TOOLS)
  add_executable(vloc-localize vloc_localize.cc)
  target_link_libraries(vloc-localize PRIVATE vloc_maps vloc_tool_main)
  add_executable(vloc-eval vloc_eval.cc eval_sequence.cc)
  target_link_libraries(vloc-eval PRIVATE vloc_maps vloc_tool_main)
  if(VLOC_INSTALL)
    install(TARGETS vloc-localize vloc-eval RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endif()

add_test(NAME cli_errors COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_errors.sh ${PROJECT_BINARY_DIR}/bin)
set_tests_properties(cli_errors PROPERTIES TIMEOUT 300)

# vloc-map build and calibrate killed with SIGKILL at 20 random moments each:
# the previous map still verifies, and no temporary file outlives the next run.
add_test(NAME kill_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/kill_test.sh ${PROJECT_BINARY_DIR}/bin)
set_tests_properties(kill_test PROPERTIES TIMEOUT 300)

# vloc-eval --sequence against figures worked out by hand (a synthetic walk with
# a kidnap); runs the built vloc-eval, so building this test builds it too.
if(TARGET vloc-eval)
  add_executable(eval_sequence_test eval_sequence_test.cc)
  target_link_libraries(eval_sequence_test PRIVATE vloc_core nlohmann_json::nlohmann_json
                        GTest::gtest GTest::gtest_main)
  target_compile_definitions(eval_sequence_test PRIVATE VLOC_BIN_DIR="${PROJECT_BINARY_DIR}/bin")
  add_dependencies(eval_sequence_test vloc-eval)
  add_test(NAME eval_sequence COMMAND eval_sequence_test)
endif()

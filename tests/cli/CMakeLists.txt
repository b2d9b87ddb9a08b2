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

# Photos as phones write them (issue 14, part 1): make_odd_photos writes the
# set from a virtual-gallery query; odd_photos.sh localises it with
# vloc-localize against ground truth (needs the build_test_maps fixture).
if(TARGET vloc-localize)
  find_package(JPEG REQUIRED)
  add_executable(make_odd_photos make_odd_photos.cc)
  target_link_libraries(make_odd_photos PRIVATE vloc_maps vloc_core PkgConfig::LIBEXIF JPEG::JPEG
                        opencv_imgcodecs opencv_imgproc)
  target_include_directories(make_odd_photos PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  add_dependencies(make_odd_photos vloc-localize)
  add_test(NAME odd_photos
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/odd_photos.sh ${PROJECT_BINARY_DIR}/bin ${VLOC_DATASETS_DIR}
            ${PROJECT_BINARY_DIR}/test_maps ${PROJECT_BINARY_DIR}/odd_photos)
  set_tests_properties(odd_photos PROPERTIES
    FIXTURES_REQUIRED vloc_data_maps SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()

# Robot trajectories in (issue 16): the virtual gallery logged as TUM and KITTI
# builds the kapture map; a generated mall's route as a TUM log localises its
# queries as well as the kapture route (kapture_to_trajectory.py writes the logs).
if(TARGET vloc-map AND TARGET vloc-localize AND TARGET vloc-eval AND TARGET vloc-sim)
  add_test(NAME trajectory_input
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/trajectory_input.sh ${PROJECT_BINARY_DIR}/bin
            ${VLOC_DATASETS_DIR} ${PROJECT_BINARY_DIR}/trajectory_input)
  set_tests_properties(trajectory_input PROPERTIES TIMEOUT 600)
endif()

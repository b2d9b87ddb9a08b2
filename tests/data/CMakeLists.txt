# Real-data tests on ../shared/datasets: a fixture builds the maps once per run.
set(VLOC_TEST_MAPS_DIR ${PROJECT_BINARY_DIR}/test_maps)
add_test(NAME build_test_maps
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/build_test_maps.sh ${PROJECT_BINARY_DIR}/bin
          ${VLOC_DATASETS_DIR} ${VLOC_TEST_MAPS_DIR})
set_tests_properties(build_test_maps PROPERTIES
  FIXTURES_SETUP vloc_data_maps SKIP_RETURN_CODE 77 TIMEOUT 1800)

add_executable(data_test data_test.cc)
target_link_libraries(data_test PRIVATE vloc_test_support vloc_maps vloc_core opencv_imgcodecs
                      GTest::gtest GTest::gtest_main)
target_compile_definitions(data_test PRIVATE
  VLOC_DATASETS_DIR="${VLOC_DATASETS_DIR}" VLOC_TEST_MAPS_DIR="${VLOC_TEST_MAPS_DIR}"
  VLOC_BIN_DIR="${PROJECT_BINARY_DIR}/bin")
gtest_discover_tests(data_test DISCOVERY_TIMEOUT 60
  PROPERTIES FIXTURES_REQUIRED vloc_data_maps TIMEOUT 1800)

# A generated mall, end to end through the command-line tools (no datasets needed).
add_test(NAME sim_end_to_end
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sim_end_to_end.sh ${PROJECT_BINARY_DIR}/bin
          ${PROJECT_BINARY_DIR}/sim_end_to_end ${CMAKE_CURRENT_SOURCE_DIR}/golden/mall-seed3.txt)
set_tests_properties(sim_end_to_end PROPERTIES TIMEOUT 900)

# A mall mapped from panoramas (vloc-sim --panoramas), its phone queries
# against the ground truth: at least 95% within (0.25 m, 2 deg).
add_test(NAME sim_panoramas
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sim_panoramas.sh ${PROJECT_BINARY_DIR}/bin
          ${PROJECT_BINARY_DIR}/sim_panoramas)
set_tests_properties(sim_panoramas PROPERTIES TIMEOUT 900)

# vloc-map update (a new wing added, one area replaced) against a fresh build
# of the union, on a generated mall.
add_test(NAME sim_update
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sim_update.sh ${PROJECT_BINARY_DIR}/bin
          ${PROJECT_BINARY_DIR}/sim_update)
set_tests_properties(sim_update PROPERTIES TIMEOUT 900)

# Look-alike malls (one chain store's front at 4 places; seeds 1 and 2):
# confident wrong-place answers and recall against the ground truth. Under
# ASan + UBSan the two seeds took 602 s here, so the limit leaves room.
add_test(NAME sim_look_alike
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sim_look_alike.sh ${PROJECT_BINARY_DIR}/bin
          ${PROJECT_BINARY_DIR}/sim_look_alike)
set_tests_properties(sim_look_alike PROPERTIES TIMEOUT 1800)

# vloc-sim's hard frames (blur, dark, mostly one textureless surface), end to
# end against ground truth: no pose more than 1 m off, and a recall floor.
add_test(NAME sim_hard_frames
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sim_hard_frames.sh ${PROJECT_BINARY_DIR}/bin
          ${PROJECT_BINARY_DIR}/sim_hard_frames)
set_tests_properties(sim_hard_frames PROPERTIES TIMEOUT 900)

# vloc-sim's 30 fps sequence against its own ground truth, and mapping/ and
# query/ unchanged by it.
add_test(NAME sim_sequence
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sim_sequence.sh ${PROJECT_BINARY_DIR}/bin
          ${PROJECT_BINARY_DIR}/sim_sequence)
set_tests_properties(sim_sequence PROPERTIES TIMEOUT 300)

# The tracker on a generated sequence against the frame-by-frame localiser:
# accuracy, no wrong "tracking", the kidnap recovered, jitter halved.
add_test(NAME sim_tracker
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sim_tracker.sh ${PROJECT_BINARY_DIR}/bin
          ${PROJECT_BINARY_DIR}/sim_tracker)
set_tests_properties(sim_tracker PROPERTIES TIMEOUT 900)

# Localisation results are pinned: the default pipeline gives the poses in
# golden/ on every shared dataset (poses_unchanged.sh says when to regenerate).
add_test(NAME poses_unchanged
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/poses_unchanged.sh ${PROJECT_BINARY_DIR}/bin
          ${VLOC_DATASETS_DIR} ${VLOC_TEST_MAPS_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/golden
          ${PROJECT_BINARY_DIR}/poses_unchanged)
set_tests_properties(poses_unchanged PROPERTIES
  FIXTURES_REQUIRED vloc_data_maps SKIP_RETURN_CODE 77 TIMEOUT 900)

# The heap a 1080p query needs stays within the issue-10 target (40 MB), counted
# byte by byte by bench_memory (built with the benchmarks).
if(TARGET bench_memory)
  add_test(NAME memory_1080p
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/memory_bound.sh $<TARGET_FILE:bench_memory>
            ${VLOC_DATASETS_DIR} ${VLOC_TEST_MAPS_DIR})
  set_tests_properties(memory_1080p PROPERTIES
    FIXTURES_REQUIRED vloc_data_maps SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()

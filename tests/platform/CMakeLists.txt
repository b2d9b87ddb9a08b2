# platform/ backends and the samples. Device tests skip (GTEST_SKIP) where no
# camera exists; real-data tests use the maps of the build_test_maps fixture.

# As vloc_add_test, plus a "platform." prefix on the discovered names so that
# `ctest -R platform` selects them (the suites are CamelCase, ctest -R is not).
function(vloc_platform_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE vloc_test_support vloc_core ${T_LIBS}
                        GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    VLOC_DATASETS_DIR="${VLOC_DATASETS_DIR}" VLOC_BIN_DIR="${PROJECT_BINARY_DIR}/bin")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_PREFIX "platform."
    PROPERTIES TIMEOUT 600)
endfunction()

# The tests link the platform's objects (not libvloc_platform.so) to reach the
# backends' private headers; the registrars come with the objects.
if(VLOC_PLATFORM_FILES)
  vloc_platform_test(platform_files_test SOURCES files_source_test.cc
                     LIBS vloc_platform_objects opencv_videoio)
endif()
if(VLOC_PLATFORM_IMU AND VLOC_PLATFORM_FILES)
  vloc_platform_test(platform_imu_test SOURCES imu_test.cc LIBS vloc_platform_objects)
endif()
if(VLOC_PLATFORM_V4L2)
  vloc_platform_test(platform_v4l2_test SOURCES v4l2_source_test.cc LIBS vloc_platform_objects)
endif()
if(VLOC_PLATFORM_LIBCAMERA)
  vloc_platform_test(platform_libcamera_test SOURCES libcamera_source_test.cc
                     LIBS vloc_platform_objects)
endif()

# localize_server over HTTP, c_app and capture_and_localize's command line, as
# programs. Not vloc_add_test: the discovered tests need the map fixture.
if(TARGET localize_server AND TARGET c_app AND TARGET capture_and_localize)
  find_package(nlohmann_json 3 CONFIG REQUIRED)  # the samples' own find is scoped to samples/
  add_executable(samples_test samples_test.cc)
  target_link_libraries(samples_test PRIVATE vloc_test_support vloc_core opencv_imgcodecs
                        opencv_imgproc PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
                        GTest::gtest GTest::gtest_main)
  target_include_directories(samples_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(samples_test PRIVATE PkgConfig::LIBEXIF)  # support/exif_writer.h
  target_compile_definitions(samples_test PRIVATE
    VLOC_DATASETS_DIR="${VLOC_DATASETS_DIR}"
    VLOC_BIN_DIR="${PROJECT_BINARY_DIR}/bin"
    VLOC_TEST_MAPS_DIR="${PROJECT_BINARY_DIR}/test_maps")
  add_dependencies(samples_test localize_server c_app capture_and_localize)
  gtest_discover_tests(samples_test DISCOVERY_TIMEOUT 60 TEST_PREFIX "samples."
    PROPERTIES FIXTURES_REQUIRED vloc_data_maps TIMEOUT 600)
endif()

# localize_server's request parsing without sockets, and the loopback load test
# (issue 14, part 5) against a real server on the virtual-gallery map; 77 when
# the dataset is absent.
if(TARGET localize_server)
  add_executable(server_request_test server_request_test.cc
                 ${PROJECT_SOURCE_DIR}/samples/localize_server/request.cc)
  target_include_directories(server_request_test PRIVATE ${PROJECT_SOURCE_DIR}/samples/localize_server)
  target_link_libraries(server_request_test PRIVATE vloc::vloc PkgConfig::HTTPLIB
                        GTest::gtest GTest::gtest_main)
  target_compile_features(server_request_test PRIVATE cxx_std_17)
  gtest_discover_tests(server_request_test DISCOVERY_TIMEOUT 60 TEST_PREFIX "samples.")
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    add_test(NAME server_load_test
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/server_load_test.py
              --server $<TARGET_FILE:localize_server>
              --map ${PROJECT_BINARY_DIR}/test_maps/virtual-gallery.vloc
              --query ${VLOC_DATASETS_DIR}/virtual-gallery/query)
    set_tests_properties(server_load_test PROPERTIES
      FIXTURES_REQUIRED vloc_data_maps SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL ON)
    # The same over HTTPS (a certificate the test makes with openssl), with a
    # second map served beside the gallery's (issue 13, part 4).
    add_test(NAME server_load_test_https
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/server_load_test.py
              --server $<TARGET_FILE:localize_server>
              --map ${PROJECT_BINARY_DIR}/test_maps/virtual-gallery.vloc
              --extra-map ${PROJECT_BINARY_DIR}/test_maps/fox.vloc
              --query ${VLOC_DATASETS_DIR}/virtual-gallery/query --tls)
    set_tests_properties(server_load_test_https PROPERTIES
      FIXTURES_REQUIRED vloc_data_maps SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL ON)
  endif()
endif()

# capture_and_localize over the virtual-gallery query, checked by a script
# against the ground truth; 77 when the dataset is absent.
find_package(Python3 COMPONENTS Interpreter)
if(TARGET capture_and_localize AND VLOC_PLATFORM_FILES AND VLOC_PLATFORM_IMU
   AND Python3_Interpreter_FOUND)
  foreach(_mode IN ITEMS kapture skip_busy)
    set(_extra "")
    if(_mode STREQUAL "skip_busy")
      set(_extra "--skip-busy")
    endif()
    add_test(NAME capture_and_localize_${_mode}
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_capture_and_localize.py
              --bin $<TARGET_FILE:capture_and_localize>
              --map ${PROJECT_BINARY_DIR}/test_maps/virtual-gallery.vloc
              --query ${VLOC_DATASETS_DIR}/virtual-gallery/query ${_extra})
    set_tests_properties(capture_and_localize_${_mode} PROPERTIES
      FIXTURES_REQUIRED vloc_data_maps SKIP_RETURN_CODE 77 TIMEOUT 900)
  endforeach()
endif()

# The samples as a user builds them: `cmake --install` this build into a
# scratch prefix, then configure samples/ as a project of its own with
# CMAKE_PREFIX_PATH=<prefix> (find_package(vloc)), build it, and run
# capture_and_localize on the virtual-gallery query (--help alone when the
# dataset or the map is absent) and c_app --help.
add_test(NAME samples_against_install_prefix
  COMMAND ${PROJECT_SOURCE_DIR}/tests/package/run_samples_package_test.sh ${PROJECT_BINARY_DIR}
          ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/test_maps/virtual-gallery.vloc
          ${VLOC_DATASETS_DIR}/virtual-gallery/query)
set_tests_properties(samples_against_install_prefix PROPERTIES
  FIXTURES_REQUIRED vloc_data_maps TIMEOUT 900 RESOURCE_LOCK vloc_build_install)
if(VLOC_PACKAGE_TEST_ENVIRONMENT)  # a sanitised build (tests/c_api/CMakeLists.txt)
  set_property(TEST samples_against_install_prefix APPEND PROPERTY ENVIRONMENT
    ${VLOC_PACKAGE_TEST_ENVIRONMENT})
endif()

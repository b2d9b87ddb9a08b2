# The Python module (sdk/bindings/python) under pytest, from the build tree, and
# once more as `cmake --install` lays it out.
add_test(NAME python_binding
  COMMAND ${VLOC_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python_binding PROPERTIES
  ENVIRONMENT "PYTHONPATH=${VLOC_PYTHON_MODULE_DIR};VLOC_TEST_MAP=${PROJECT_BINARY_DIR}/test_maps/virtual-gallery.vloc;VLOC_TEST_QUERY_PGM=${PROJECT_BINARY_DIR}/tests/c_api/query.pgm;VLOC_DATASETS_DIR=${VLOC_DATASETS_DIR}"
  FIXTURES_REQUIRED "vloc_data_maps;vloc_c_api_query" TIMEOUT 600)
if(VLOC_INSTALL)
  add_test(NAME python_installed
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/installed_module.sh ${CMAKE_COMMAND} ${PROJECT_BINARY_DIR}
            ${VLOC_PYTHON_EXECUTABLE} ${CMAKE_CURRENT_BINARY_DIR}/prefix)
  set_tests_properties(python_installed PROPERTIES TIMEOUT 300 RESOURCE_LOCK vloc_build_install)
endif()

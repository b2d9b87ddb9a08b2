add_test(NAME cli_errors COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_errors.sh ${PROJECT_BINARY_DIR}/bin)

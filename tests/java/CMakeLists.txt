# The Java binding (sdk/bindings/java) against ground truth and bad input: a
# plain runner (no JUnit in the build), run on the JDK that built vloc.jar.
include(UseJava)
add_jar(vloc_java_test SOURCES LocalizeTest.java INCLUDE_JARS ${VLOC_JAVA_JAR}
  OUTPUT_NAME vloc-java-test OUTPUT_DIR ${PROJECT_BINARY_DIR}/java)
add_dependencies(vloc_java_test vloc_jar vloc_jni)
add_test(NAME java_binding
  COMMAND ${Java_JAVA_EXECUTABLE} -Djava.awt.headless=true
          -Djava.library.path=$<TARGET_FILE_DIR:vloc_jni>
          -cp ${VLOC_JAVA_JAR}:${PROJECT_BINARY_DIR}/java/vloc-java-test.jar LocalizeTest
          ${PROJECT_BINARY_DIR}/test_maps/virtual-gallery.vloc ${VLOC_DATASETS_DIR})
set_tests_properties(java_binding PROPERTIES
  FIXTURES_REQUIRED vloc_data_maps SKIP_RETURN_CODE 77 TIMEOUT 600)

# Bindings over the C API (README.md). Each is ON where its toolchain is found:
# Python needs pybind11 (pybind11-dev, python3-dev), Java a JDK (default-jdk).
# The embedded profile has neither; an Android build gets the JNI library
# alone when VLOC_BUILD_JAVA is ON (toolchains/README.md).
if(VLOC_EMBEDDED)
  return()
endif()
add_subdirectory(python)
add_subdirectory(java)

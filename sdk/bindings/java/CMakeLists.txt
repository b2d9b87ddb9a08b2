# The Java binding (README.md): vloc.jar (package org.vloc) and libvloc_jni.so,
# the JNI half in C over the C API. javac -h generates the JNI headers from
# the Java classes as the jar is built, so the C side is compiled against the
# declarations it implements. On a host the JDK (Debian default-jdk-headless)
# gives javac, jar and jni.h; under the Android toolchain jni.h comes from the
# NDK's sysroot and the same library is built for the device.
find_package(Java 11 QUIET COMPONENTS Development)
set(_vloc_jni_hints)
if(Java_JAVAC_EXECUTABLE AND NOT ANDROID)
  get_filename_component(_vloc_javac "${Java_JAVAC_EXECUTABLE}" REALPATH)
  get_filename_component(_vloc_jdk "${_vloc_javac}" DIRECTORY)
  get_filename_component(_vloc_jdk "${_vloc_jdk}" DIRECTORY)
  list(APPEND _vloc_jni_hints "${_vloc_jdk}/include")
endif()
if(DEFINED ENV{JAVA_HOME})
  list(APPEND _vloc_jni_hints "$ENV{JAVA_HOME}/include")
endif()
if(ANDROID)
  find_path(VLOC_JNI_INCLUDE_DIR jni.h)
  set(VLOC_JNI_MD_INCLUDE_DIR ${VLOC_JNI_INCLUDE_DIR})
else()
  find_path(VLOC_JNI_INCLUDE_DIR jni.h HINTS ${_vloc_jni_hints} NO_CMAKE_FIND_ROOT_PATH)
  find_path(VLOC_JNI_MD_INCLUDE_DIR jni_md.h HINTS "${VLOC_JNI_INCLUDE_DIR}/linux"
            NO_CMAKE_FIND_ROOT_PATH)
endif()
set(_vloc_java_default OFF)
if(Java_FOUND AND VLOC_JNI_INCLUDE_DIR AND VLOC_JNI_MD_INCLUDE_DIR)
  set(_vloc_java_default ON)
endif()
option(VLOC_BUILD_JAVA "Build vloc.jar and libvloc_jni (needs a JDK: default-jdk-headless)"
       ${_vloc_java_default})
if(NOT VLOC_BUILD_JAVA)
  if(NOT _vloc_java_default)
    message(STATUS "vloc: the Java binding needs a JDK 11 or later "
                   "(apt-get install default-jdk-headless); skipped")
  endif()
  return()
endif()
if(NOT _vloc_java_default)
  message(FATAL_ERROR "VLOC_BUILD_JAVA is ON but javac or jni.h is missing "
                      "(apt-get install default-jdk-headless, or set JAVA_HOME)")
endif()

include(UseJava)
set(CMAKE_JAVA_COMPILE_FLAGS -encoding UTF-8 -Xlint:all -Werror --release 11)
file(GLOB _vloc_java_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/org/vloc/*.java)
add_jar(vloc_jar SOURCES ${_vloc_java_sources}
  OUTPUT_NAME vloc OUTPUT_DIR ${PROJECT_BINARY_DIR}/java
  GENERATE_NATIVE_HEADERS vloc_jni_headers DESTINATION ${CMAKE_CURRENT_BINARY_DIR}/jni-headers)

add_library(vloc_jni SHARED jni/vloc_jni.c)
target_include_directories(vloc_jni PRIVATE ${VLOC_JNI_INCLUDE_DIR} ${VLOC_JNI_MD_INCLUDE_DIR})
target_link_libraries(vloc_jni PRIVATE vloc_jni_headers vloc::vloc)
set_target_properties(vloc_jni PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
  C_VISIBILITY_PRESET default INSTALL_RPATH "$ORIGIN")
target_compile_options(vloc_jni PRIVATE
  $<$<C_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Werror -Wno-unused-parameter>)
if(VLOC_INSTALL)
  install(TARGETS vloc_jni LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install_jar(vloc_jar DESTINATION ${CMAKE_INSTALL_DATADIR}/java)
endif()
set(VLOC_JAVA_JAR ${PROJECT_BINARY_DIR}/java/vloc.jar CACHE INTERNAL "")

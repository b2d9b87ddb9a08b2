# The Python module `vloc` (pybind11): build/python/vloc.*.so, importable with
# PYTHONPATH=build/python, installed by `cmake --install` into
# VLOC_PYTHON_INSTALL_DIR. Debian's interpreter is the one its python3-*
# packages (pybind11, numpy, pytest) serve, so it is preferred when present.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 QUIET COMPONENTS Interpreter Development.Module)
set(_vloc_python_default OFF)
if(Python3_FOUND)
  find_package(pybind11 CONFIG QUIET)
  if(pybind11_FOUND)
    set(_vloc_python_default ON)
  endif()
endif()
option(VLOC_BUILD_PYTHON "Build the Python module (needs pybind11-dev, python3-dev)"
       ${_vloc_python_default})
if(NOT VLOC_BUILD_PYTHON)
  if(NOT _vloc_python_default)
    message(STATUS "vloc: the Python module needs pybind11 and Python 3 headers "
                   "(apt-get install pybind11-dev python3-dev); skipped")
  endif()
  return()
endif()
if(NOT pybind11_FOUND)
  find_package(pybind11 CONFIG REQUIRED)
endif()

pybind11_add_module(vloc_python MODULE vloc_python.cc)
target_link_libraries(vloc_python PRIVATE vloc::vloc Eigen3::Eigen)
target_compile_features(vloc_python PRIVATE cxx_std_17)
target_compile_options(vloc_python PRIVATE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wno-unused-parameter>)
set(VLOC_PYTHON_INSTALL_DIR
    "${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages"
    CACHE STRING "Where cmake --install puts the Python module, relative to the prefix")
file(RELATIVE_PATH _vloc_py_to_lib "/${VLOC_PYTHON_INSTALL_DIR}" "/${CMAKE_INSTALL_LIBDIR}")
set_target_properties(vloc_python PROPERTIES
  OUTPUT_NAME vloc
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python
  INSTALL_RPATH "$ORIGIN/${_vloc_py_to_lib}")
if(VLOC_INSTALL)
  install(TARGETS vloc_python LIBRARY DESTINATION ${VLOC_PYTHON_INSTALL_DIR})
endif()
set(VLOC_PYTHON_MODULE_DIR ${PROJECT_BINARY_DIR}/python CACHE INTERNAL "")
set(VLOC_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} CACHE INTERNAL "")

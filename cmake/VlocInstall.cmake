# Install and export rules (VLOC_INSTALL): the shared and static libraries, the
# headers, a CMake package with a version file, and a pkg-config file; plus a
# build-tree export so that another project can use an uninstalled build
# (find_package(vloc) with vloc_DIR=<build>).
#
# Two export sets, so that find_package(vloc) of the shared library needs no
# OpenCV or zstd CMake files: vloc::vloc carries no link dependencies, while
# vloc::vloc_static (COMPONENTS static) brings OpenCV and zstd in.
include(CMakePackageConfigHelpers)
set(VLOC_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/vloc)

install(TARGETS vloc EXPORT vlocTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS vloc_static EXPORT vlocStaticTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/sdk/include/vloc
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h" PATTERN "*.hpp")
install(EXPORT vlocTargets NAMESPACE vloc:: DESTINATION ${VLOC_CMAKE_DIR})
install(EXPORT vlocStaticTargets NAMESPACE vloc:: DESTINATION ${VLOC_CMAKE_DIR})

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/vlocConfig.cmake.in
  ${PROJECT_BINARY_DIR}/vlocConfig.cmake INSTALL_DESTINATION ${VLOC_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/vlocConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/vlocConfig.cmake ${PROJECT_BINARY_DIR}/vlocConfigVersion.cmake
  DESTINATION ${VLOC_CMAKE_DIR})

# The build tree as a package of its own: the same config file beside export
# files that point into the build and source trees.
export(EXPORT vlocTargets NAMESPACE vloc:: FILE ${PROJECT_BINARY_DIR}/vlocTargets.cmake)
export(EXPORT vlocStaticTargets NAMESPACE vloc:: FILE ${PROJECT_BINARY_DIR}/vlocStaticTargets.cmake)

# pkg-config, relocatable: the prefix is found relative to the .pc file itself.
file(RELATIVE_PATH VLOC_PC_RELATIVE_PREFIX ${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig ${CMAKE_INSTALL_PREFIX})
string(REGEX REPLACE "/$" "" VLOC_PC_RELATIVE_PREFIX "${VLOC_PC_RELATIVE_PREFIX}")
configure_file(${PROJECT_SOURCE_DIR}/cmake/vloc.pc.in ${PROJECT_BINARY_DIR}/vloc.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/vloc.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

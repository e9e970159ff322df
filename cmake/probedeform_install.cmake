# cmake --install: the command-line program, libprobedeform with its headers, a CMake
# package (find_package(probedeform), target probedeform::probedeform) and probedeform.pc.
# Both packages find the library relative to themselves, so an installed tree can move.
include(CMakePackageConfigHelpers)

set(probedeform_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/probedeform)
# The installed program and library find libprobedeform's neighbours, not the build tree.
set_target_properties(probedeform_shared PROPERTIES INSTALL_RPATH "$ORIGIN")
set_target_properties(probedeform PROPERTIES EXPORT_NAME cli)

install(TARGETS probedeform probedeform_shared EXPORT probedeformTargets
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/probedeform DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT probedeformTargets NAMESPACE probedeform:: DESTINATION ${probedeform_cmake_dir})

configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/probedeformConfig.cmake.in
  ${PROJECT_BINARY_DIR}/probedeformConfig.cmake INSTALL_DESTINATION ${probedeform_cmake_dir})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/probedeformConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/probedeformConfig.cmake ${PROJECT_BINARY_DIR}/probedeformConfigVersion.cmake
  DESTINATION ${probedeform_cmake_dir})

file(RELATIVE_PATH probedeform_pc_to_prefix /prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig /prefix)
configure_file(${CMAKE_CURRENT_LIST_DIR}/probedeform.pc.in ${PROJECT_BINARY_DIR}/probedeform.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/probedeform.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# `cmake --install build [--prefix DIR]`: the programs fdem and fdem-screen,
# the solver library with its headers, the material library and an exported
# CMake package, so that another project can
#
#   find_package(fdem REQUIRED)
#   target_link_libraries(app PRIVATE fdem::fdem)
#
# (tests/install builds such a consumer against an installed tree).
include(CMakePackageConfigHelpers)

set(FDEM_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/fdem)
set(FDEM_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/fdem)

install(TARGETS fdem EXPORT fdemTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/fdem)
install(TARGETS fdem_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(TARGET fdem_screen_cli)
  install(TARGETS fdem_screen_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/fdem/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/fdem
        FILES_MATCHING PATTERN "*.h"
        PATTERN "app" EXCLUDE PATTERN "data" EXCLUDE)
install(FILES ${PROJECT_BINARY_DIR}/fdem/generated/core/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/fdem/core)
install(FILES ${FDEM_DATA_DIR}/materials.toml DESTINATION ${FDEM_INSTALL_DATADIR})
install(FILES ${PROJECT_SOURCE_DIR}/LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/fdem)

install(EXPORT fdemTargets NAMESPACE fdem:: DESTINATION ${FDEM_INSTALL_CMAKEDIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/fdemConfig.cmake.in
  ${PROJECT_BINARY_DIR}/fdemConfig.cmake
  INSTALL_DESTINATION ${FDEM_INSTALL_CMAKEDIR}
  PATH_VARS FDEM_INSTALL_DATADIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/fdemConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/fdemConfig.cmake ${PROJECT_BINARY_DIR}/fdemConfigVersion.cmake
              ${PROJECT_SOURCE_DIR}/cmake/FdemImportedTargets.cmake
        DESTINATION ${FDEM_INSTALL_CMAKEDIR})

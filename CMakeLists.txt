cmake_minimum_required(VERSION 3.25)
# Flags of the "Developer" build type; must be set before project() so that
# CMake initialises CMAKE_<LANG>_FLAGS_DEVELOPER from them.
set(CMAKE_CXX_FLAGS_DEVELOPER_INIT "-O2 -g")
set(CMAKE_C_FLAGS_DEVELOPER_INIT "-O2 -g")
project(fdem VERSION 0.1.0 LANGUAGES C CXX
  DESCRIPTION "Combined finite/discrete element analysis of impact damage in composite laminates")

# Release by default; "Developer" adds strict warnings and libstdc++ assertions.
set(_fdem_build_types Release Debug RelWithDebInfo Developer)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set_property(CACHE CMAKE_BUILD_TYPE PROPERTY STRINGS ${_fdem_build_types})

include(GNUInstallDirs)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(FdemCompilerOptions)
include(FdemDependencies)

option(FDEM_BUILD_TESTS "Build the test suite" ON)
option(FDEM_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)

set(FDEM_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/fdem/data)

add_subdirectory(fdem)
add_subdirectory(screen)
include(FdemInstall)
if(FDEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FDEM_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

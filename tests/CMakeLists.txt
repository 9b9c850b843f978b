find_package(GTest REQUIRED)
include(GoogleTest)

# fdem_add_gtest(NAME SOURCES src... LABELS l... [TIMEOUT s] [DEFINITIONS d...]
#                [PROPERTIES p v ...])
# One GoogleTest program; its tests are registered individually with ctest
# (PROPERTIES are added to each). Tests labelled "long" are left out of the
# default suite (ctest -LE long).
function(fdem_add_gtest name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LABELS;DEFINITIONS;PROPERTIES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE fdem::fdem Eigen3::Eigen GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_compile_definitions(${name} PRIVATE
    FDEM_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
    FDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    FDEM_BINARY="$<TARGET_FILE:fdem_cli>" ${ARG_DEFINITIONS})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  # One label only: gtest_discover_tests splits a list of labels into
  # separate property arguments (CMake 3.25).
  list(LENGTH ARG_LABELS n_labels)
  if(n_labels GREATER 1)
    message(FATAL_ERROR "fdem_add_gtest(${name}): give one label, not ${ARG_LABELS}")
  endif()
  gtest_discover_tests(${name}
    PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT} ${ARG_PROPERTIES}
    DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(unit)
add_subdirectory(verification)
add_subdirectory(cli)
add_subdirectory(examples)
add_subdirectory(screen)
add_subdirectory(fuzz)

# The library's layering on its #include graph: the input description
# (model/model.h) reaches no implementation header; the 2D and 3D element
# sets do not include each other (tests/layering/check_layering.py).
add_test(NAME layering.includes
         COMMAND ${FDEM_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layering.py
                 --root ${PROJECT_SOURCE_DIR}/fdem)
set_tests_properties(layering.includes PROPERTIES LABELS unit TIMEOUT 60)

# cmake --install, and a project of someone else's that finds the installed
# package (find_package(fdem), fdem::fdem) and runs the solver with it
# (tests/install).
add_test(NAME install.consumer
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/install_test
                 -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/install/consumer
                 -DMODEL=${CMAKE_CURRENT_SOURCE_DIR}/data/cli/good.toml
                 -DFDEM_SOURCE=${PROJECT_SOURCE_DIR}/fdem
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install/install_and_consume.cmake)
set_tests_properties(install.consumer PROPERTIES LABELS unit TIMEOUT 300)

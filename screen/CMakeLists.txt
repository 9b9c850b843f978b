# fdem-screen: the global dolfinx pre-analysis (issue 6, docs/screen.md).
#
# The core (case file, material point, indices, marking) needs no dolfinx
# and is always built; the analysis and the program need dolfinx 0.5.2,
# which scripts/setup.sh installs. Without it they are skipped with a
# message.

add_library(fdem_screen_core
  src/case_file.cpp
  src/material_point.cpp
  src/region.cpp
  src/output.cpp
)
add_library(fdem::screen_core ALIAS fdem_screen_core)
target_include_directories(fdem_screen_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/src>)
target_link_libraries(fdem_screen_core
  PUBLIC fdem::fdem Eigen3::Eigen
  PRIVATE nlohmann_json::nlohmann_json)

set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python with dolfinx and ffcx (the system one)")
find_package(DOLFINX 0.5.2 QUIET)
if(NOT DOLFINX_FOUND)
  message(STATUS "fdem-screen: dolfinx 0.5.2 not found; the screen program is not built (bash scripts/setup.sh installs it)")
  set(FDEM_HAVE_SCREEN OFF PARENT_SCOPE)
  return()
endif()
set(FDEM_HAVE_SCREEN ON PARENT_SCOPE)

# One form file per cell type, from one template, compiled by ffcx.
set(_forms_dir ${CMAKE_CURRENT_BINARY_DIR}/forms)
set(_form_sources)
foreach(_variant "hexahedron;3;2;4" "quadrilateral;2;2;4" "tetrahedron;3;2;2" "triangle;2;2;2")
  list(GET _variant 0 SCREEN_CELL)
  list(GET _variant 1 SCREEN_GDIM)
  list(GET _variant 2 SCREEN_DEGREE)
  list(GET _variant 3 SCREEN_QDEG)
  set(_name screen_${SCREEN_CELL})
  configure_file(forms/solid.py.in ${_forms_dir}/${_name}.py @ONLY)
  add_custom_command(
    OUTPUT ${_forms_dir}/${_name}.c ${_forms_dir}/${_name}.h
    COMMAND ${Python3_EXECUTABLE} -m ffcx ${_name}.py -o ${_forms_dir}
    DEPENDS ${_forms_dir}/${_name}.py ${CMAKE_CURRENT_SOURCE_DIR}/forms/solid.py.in
    WORKING_DIRECTORY ${_forms_dir}
    COMMENT "ffcx: compiling the UFL forms of ${_name}"
    VERBATIM)
  list(APPEND _form_sources ${_forms_dir}/${_name}.c)
endforeach()

add_library(fdem_screen_forms STATIC ${_form_sources})
target_include_directories(fdem_screen_forms PUBLIC ${_forms_dir})
# Generated C: warnings are ffcx's, not ours.
target_compile_options(fdem_screen_forms PRIVATE -w)
target_link_libraries(fdem_screen_forms PUBLIC dolfinx)

add_library(fdem_screen
  src/analysis.cpp
  src/mesh_builder.cpp
)
add_library(fdem::screen ALIAS fdem_screen)
target_link_libraries(fdem_screen
  PUBLIC fdem::screen_core dolfinx
  PRIVATE fdem_screen_forms nlohmann_json::nlohmann_json gmsh::gmsh)
target_link_libraries(fdem_screen PRIVATE fdem::options)

add_executable(fdem_screen_cli app/main.cpp)
set_target_properties(fdem_screen_cli PROPERTIES OUTPUT_NAME fdem-screen RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(fdem_screen_cli PRIVATE fdem_screen fdem::options CLI11::CLI11)

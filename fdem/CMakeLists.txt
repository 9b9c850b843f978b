configure_file(core/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/core/version.h @ONLY)

add_library(fdem
  driver/cfc_filter.cpp
  driver/interface_report.cpp
  driver/run.cpp
  driver/run_output.cpp
  element/block_schedule.cpp
  element/element_set.cpp
  element/failure_band.cpp
  element/law_registry.cpp
  element/solid3d.cpp
  element/tri3_plane_stress.cpp
  io/atomic_file.cpp
  io/toml_reader.cpp
  io/xdmf_writer.cpp
  material/elastic_material.cpp
  material/hashin.cpp
  material/hoffman.cpp
  material/hoffman_law.cpp
  material/material_library.cpp
  mesh/geo_scan.cpp
  mesh/gmsh_reader.cpp
  mesh/isolated_reader.cpp
  mesh/mesh_codec.cpp
  mesh/mesh.cpp
  model/model_file.cpp
  model/time_function.cpp
  mesh/bodies.cpp
  mesh/crack_former.cpp
  mesh/crack_former_3d.cpp
  contact/penalty_contact.cpp
  contact/cohesive_law.cpp
  contact/bonded_interface.cpp
  solver/explicit_solver.cpp
  solver/topology.cpp
)
add_library(fdem::fdem ALIAS fdem)
target_include_directories(fdem PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/fdem>)
# The material library: in the source tree, and where `cmake --install`
# puts it (material/material_library.cpp looks next to the program first).
target_compile_definitions(fdem PRIVATE
  FDEM_DATA_DIR="${FDEM_DATA_DIR}"
  FDEM_INSTALL_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/fdem"
  FDEM_INSTALL_DATA_SUBDIR="${CMAKE_INSTALL_DATADIR}/fdem")
# The project's warnings and flags reach the targets built here, not the
# projects that link the installed library.
target_compile_features(fdem PUBLIC cxx_std_20)
target_link_libraries(fdem
  PUBLIC $<BUILD_INTERFACE:fdem_options> OpenMP::OpenMP_CXX tomlplusplus::tomlplusplus fmt::fmt
  PRIVATE Eigen3::Eigen gmsh::gmsh hdf5::hdf5 MPI::MPI_C nlohmann_json::nlohmann_json)

add_executable(fdem_cli app/main.cpp)
set_target_properties(fdem_cli PROPERTIES OUTPUT_NAME fdem RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(fdem_cli PRIVATE fdem CLI11::CLI11)

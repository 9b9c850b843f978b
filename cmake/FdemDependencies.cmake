# Dependencies from Debian 12 packages, by imported target.
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(fmt REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# HDF5 1.10 (OpenMPI build, as dolfinx uses it; only the serial C API is
# used by fdem, the parallel build's headers include mpi.h, hence MPI) and
# gmsh (no CMake package): FdemImportedTargets.cmake, shared with the
# installed package.
include(${CMAKE_CURRENT_LIST_DIR}/FdemImportedTargets.cmake)

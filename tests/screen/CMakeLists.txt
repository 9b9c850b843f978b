# Tests of fdem-screen (issue 6). The core needs no dolfinx; the analysis
# tests run only where dolfinx is found (scripts/setup.sh installs it).
fdem_add_gtest(test_screen_core SOURCES test_screen_core.cpp LABELS unit)
target_link_libraries(test_screen_core PRIVATE fdem::screen_core)

if(FDEM_HAVE_SCREEN)
  fdem_add_gtest(test_screen SOURCES test_screen.cpp LABELS verification)
  target_link_libraries(test_screen PRIVATE fdem::screen)
endif()

# The fdem-screen program as a user runs it (label cli): the bundled plate
# case with a check of its files, serial against two MPI ranks, and the
# bad inputs of issue 6 (exit code 2 and a one-line message naming file,
# key and value; tests/cli/expect_failure.cmake).
if(FDEM_HAVE_SCREEN)
  set(_screen_data ${PROJECT_SOURCE_DIR}/tests/data/screen)
  set(_screen_out ${CMAKE_CURRENT_BINARY_DIR}/out)
  set(_expect ${PROJECT_SOURCE_DIR}/tests/cli/expect_failure.cmake)
  find_program(FDEM_MPIEXEC NAMES mpirun mpiexec)
  set(_mpi_env "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1;OPENBLAS_NUM_THREADS=1")

  function(fdem_screen_cli_test name code regex)
    cmake_parse_arguments(ARG "" "CLEAN;FIXTURE;TIMEOUT" "ARGS;PREFIX" ${ARGN})
    set(cmd ${ARG_PREFIX} "$<TARGET_FILE:fdem_screen_cli>" ${ARG_ARGS})
    set(extra "")
    if(ARG_CLEAN)
      list(APPEND extra "-DCLEAN_DIR=${ARG_CLEAN}")
    endif()
    add_test(NAME cli.screen_${name}
             COMMAND ${CMAKE_COMMAND} "-DCMD=${cmd}" "-DEXPECT_CODE=${code}" "-DREGEX=${regex}" ${extra}
                     -P ${_expect})
    if(NOT ARG_TIMEOUT)
      set(ARG_TIMEOUT 120)
    endif()
    set_tests_properties(cli.screen_${name} PROPERTIES LABELS cli TIMEOUT ${ARG_TIMEOUT}
                         ENVIRONMENT "${_mpi_env}")
    if(ARG_FIXTURE)
      set_tests_properties(cli.screen_${name} PROPERTIES FIXTURES_SETUP ${ARG_FIXTURE})
    endif()
  endfunction()

  fdem_screen_cli_test(plate_case 0 ".*"
    ARGS ${PROJECT_SOURCE_DIR}/examples/plate_impact/case.toml --out ${_screen_out}/plate_case --quiet
    CLEAN ${_screen_out}/plate_case FIXTURE screen_plate_case)
  fdem_screen_cli_test(serial 0 ".*"
    ARGS ${_screen_data}/clamped_plate.toml --out ${_screen_out}/serial --quiet
    CLEAN ${_screen_out}/serial FIXTURE screen_serial)
  if(FDEM_MPIEXEC)
    fdem_screen_cli_test(newmark_mpi2 0 ".*"
      PREFIX ${FDEM_MPIEXEC} -n 2 --bind-to none
      ARGS ${_screen_data}/newmark_bar.toml --out ${_screen_out}/newmark_mpi2 --quiet
      CLEAN ${_screen_out}/newmark_mpi2 FIXTURE screen_newmark_mpi2)
    fdem_screen_cli_test(mpi2 0 ".*"
      PREFIX ${FDEM_MPIEXEC} -n 2 --bind-to none
      ARGS ${_screen_data}/clamped_plate.toml --out ${_screen_out}/mpi2 --quiet
      CLEAN ${_screen_out}/mpi2 FIXTURE screen_mpi2)
  endif()
  execute_process(COMMAND ${FDEM_TEST_PYTHON} -c "import h5py, numpy"
                  RESULT_VARIABLE _screen_py_ok OUTPUT_QUIET ERROR_QUIET)
  if(_screen_py_ok EQUAL 0)
    # check_screen_outputs.py on the folder of the test that sets up FIXTURE.
    # EXPECT: options of check_screen_outputs.py on what the region holds.
    function(fdem_screen_output_check name dir plies fixture)
      cmake_parse_arguments(ARG "" "" "EXPECT" ${ARGN})
      add_test(NAME cli.screen_${name}_outputs
               COMMAND ${FDEM_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_screen_outputs.py ${dir} ${plies}
                       ${ARG_EXPECT})
      set_tests_properties(cli.screen_${name}_outputs PROPERTIES LABELS cli FIXTURES_REQUIRED ${fixture})
    endfunction()
    # What the regions hold. The plate: the largest Hoffman index in the
    # top ply (0) in the cell under the load at the quarter's centre corner
    # (cells of 3.8 mm: centroid (1.91, 1.95)), 11 cells marked, no
    # interface critical (the marked count and the index 0.334 are
    # regression values of this code). The clamped plate: in its loaded
    # ply next to the centre of the load patch (20, 20), 32 cells. The bar
    # under a sudden end load: the peak at the loaded end (x = 100), 0.0983,
    # nothing marked.
    set(_clamped EXPECT --peak 0 19 21 2 --peak-index 0.793 0.01 --critical-plies 0
                        --critical-interfaces none --marked 32)
    fdem_screen_output_check(plate_case ${_screen_out}/plate_case 5 screen_plate_case
      EXPECT --peak 0 1.905 1.954 0.5 --peak-index 0.3345 0.01 --critical-plies 0
             --critical-interfaces none --marked 11)
    fdem_screen_output_check(serial ${_screen_out}/serial 3 screen_serial ${_clamped})
    if(FDEM_MPIEXEC)
      fdem_screen_output_check(mpi2 ${_screen_out}/mpi2 3 screen_mpi2 ${_clamped})
      fdem_screen_output_check(newmark_mpi2 ${_screen_out}/newmark_mpi2 1 screen_newmark_mpi2
        EXPECT --peak 0 99.5 0 1 --peak-index 0.0983 0.01 --critical-plies none --marked 0)
      add_test(NAME cli.screen_mpi2_same_marked_set
               COMMAND ${FDEM_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/compare_regions.py
                       ${_screen_out}/serial/region.json ${_screen_out}/mpi2/region.json)
      set_tests_properties(cli.screen_mpi2_same_marked_set PROPERTIES LABELS cli
                           FIXTURES_REQUIRED "screen_serial;screen_mpi2")
    endif()
  endif()
  fdem_screen_cli_test(unknown_material 2 "bad_material[.]toml:9:12: layup[.]material = 'T900/unknown': unknown material"
    ARGS ${_screen_data}/bad_material.toml --out ${_screen_out}/bad)
  fdem_screen_cli_test(zero_thickness_ply 2 "bad_ply[.]toml:11:13: layup[.]thickness = .*ply 2 has thickness 0"
    ARGS ${_screen_data}/bad_ply.toml --out ${_screen_out}/bad)
  fdem_screen_cli_test(threshold_out_of_range 2 "bad_threshold[.]toml:33:13: screen[.]threshold = -0[.]4: must lie in [(]0, inf[)]"
    ARGS ${_screen_data}/bad_threshold.toml --out ${_screen_out}/bad)
  fdem_screen_cli_test(load_on_no_boundary 2 "bad_load[.]toml:25:10: loads[[]0[]][.]center = [[]60, 20[]]: .*loads no boundary"
    ARGS ${_screen_data}/bad_load.toml --out ${_screen_out}/bad)
  # Nonsense input from the mutation sweep: exit code 2 and the limit.
  fdem_screen_cli_test(tiny_shear_strength 2 "tiny_shear_strength[.]toml:[0-9]+:[0-9]+: interface[.]shear_strength = 1e-300: a strength must lie in [[]0[.]001, 1e[+]06[]] MPa"
    ARGS ${_screen_data}/tiny_shear_strength.toml --out ${_screen_out}/bad)
  fdem_screen_cli_test(steps_overflow 2 "steps_overflow[.]toml:[0-9]+:[0-9]+: screen[.]steps = 4294967298: must lie in [[]1, 10000[]]"
    ARGS ${_screen_data}/steps_overflow.toml --out ${_screen_out}/bad)
  fdem_screen_cli_test(cells_per_ply_overflow 2 "cells_per_ply_overflow[.]toml:[0-9]+:[0-9]+: screen[.]mesh[.]cells_per_ply = 4294967297: must lie in [[]1, 64[]]"
    ARGS ${_screen_data}/cells_per_ply_overflow.toml --out ${_screen_out}/bad)
  fdem_screen_cli_test(huge_length 2 "huge_length[.]toml:[0-9]+:[0-9]+: structure[.]length = 1e[+]308: a length must lie in [[]1e-06, 1e[+]06[]] mm"
    ARGS ${_screen_data}/huge_length.toml --out ${_screen_out}/bad)
  fdem_screen_cli_test(subnormal_size 2 "subnormal_size[.]toml:[0-9]+:[0-9]+: screen[.]mesh[.]size = 1e-320: must be a positive normal number"
    ARGS ${_screen_data}/subnormal_size.toml --out ${_screen_out}/bad)
  fdem_screen_cli_test(mesh_too_many_cells 2 "mesh_too_many_cells[.]toml:[0-9]+:[0-9]+: screen[.]mesh[.]size = 0[.]001: the mesh would have 4[.]8e[+]09 cells [(]4e[+]04 x 4e[+]04 x 3 hexahedra .*more than the limit of 2147483647 cells"
    ARGS ${_screen_data}/mesh_too_many_cells.toml --out ${_screen_out}/bad)
  fdem_screen_cli_test(mesh_too_much_memory 2 "mesh_too_much_memory[.]toml:[0-9]+:[0-9]+: screen[.]mesh[.]size = 0[.]01: the mesh would have 4[.]8e[+]07 cells .* and need about 1[.]92e[+]04 GB [(]400 kB a hexahedron with the direct solver, measured[)], more than the machine's physical memory of [0-9.e+]+ GB"
    ARGS check ${_screen_data}/mesh_too_much_memory.toml)
  # Found by the fuzzer (tests/fuzz): a ply angle of -1e308 (Newton diverged,
  # exit 1) and a force of 1e308 N ("the loads give no force").
  fdem_screen_cli_test(huge_angle 2 "huge_angle[.]toml:[0-9]+:[0-9]+: layup[.]angles = [[]-1e[+]308[]]: ply 1 has the angle -1e[+]308: a fibre angle in degrees must lie in [[]-360, 360[]]"
    ARGS ${_screen_data}/huge_angle.toml --out ${_screen_out}/bad)
  fdem_screen_cli_test(huge_force 2 "huge_force[.]toml:[0-9]+:[0-9]+: loads[[]0[]][.]force = [[]1e[+]308, 0, 0[]]: a component of 1e[+]308 N is beyond the limit 1e[+]12 N"
    ARGS ${_screen_data}/huge_force.toml --out ${_screen_out}/bad)
  fdem_screen_cli_test(long_plate 2 "long_plate[.]toml:[0-9]+:[0-9]+: structure[.]length = 1000000: the mesh would have 3e[+]07 cells .*more than the machine's physical memory"
    ARGS ${_screen_data}/long_plate.toml --out ${_screen_out}/bad)
endif()

# The workflow's maps of the plate case, checked against region.json.
if(FDEM_HAVE_SCREEN AND _screen_py_ok EQUAL 0)
  add_test(NAME cli.screen_plate_case_maps
           COMMAND ${FDEM_TEST_PYTHON} ${PROJECT_SOURCE_DIR}/workflows/screen_maps.py ${_screen_out}/plate_case --check)
  set_tests_properties(cli.screen_plate_case_maps PROPERTIES LABELS cli FIXTURES_REQUIRED screen_plate_case)
endif()

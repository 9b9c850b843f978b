# The bundled DCB example (examples/dcb: dcb.geo, dcb.toml), included by
# tests/cli/CMakeLists.txt (it uses fdem_cli_test, fdem_cli_output_test,
# FDEM_CLI_OUT and FDEM_TEST_PYTHON from there).
#
# cli.dcb_example_check: `fdem check` reports the interface's 295 bonds,
# the 123 on the initial crack (the box x = [0, 25]), the cohesive zone
# over 4.08 elements, and prints no warning (a zone of fewer than 3
# elements, a crack over every bond).
# cli.dcb_example_run: the run to the stop condition (opening 5 mm at
# t = 10.25 ms), about 20 s on one core; cli.dcb_example_outputs checks its
# folder and energy audit; cli.dcb_example_curve the load-opening curve
# against modified beam theory (workflows/dcb_curve.py --check: initial
# stiffness, filtered peak, propagation branch; its limits and measured
# values are in the script's LIMITS).
# cli.dcb_example_curve_can_fail: the same curve against the theory of a
# 23% lower GIc (0.75 N/mm) must fail the peak and branch checks
# (measured: peak 0.18, branch 0.26 off, limits 0.12, 0.11).
set(_dcb_model ${PROJECT_SOURCE_DIR}/examples/dcb/dcb.toml)
set(_dcb_out ${FDEM_CLI_OUT}/dcb_example)
set(_dcb_script ${PROJECT_SOURCE_DIR}/workflows/dcb_curve.py)

fdem_cli_test(dcb_example_check 0
              "kinematics small [(]given[)]; 2 bodies, 0 contact pairs.*interface lower-upper: 295 bonds [(]123 on the initial crack[)], area 1500 mm.2, node spacing 0[.]375 mm. cohesive zone mode I 1[.]53 mm, mode II 1[.]74 mm: 4[.]08 elements.*stop.0.: upper_end[.]uy - lower_end[.]uy >= 5"
              ARGS check ${_dcb_model})
# expect_failure.cmake echoes stderr: no warning may appear in it.
set_tests_properties(cli.dcb_example_check PROPERTIES FAIL_REGULAR_EXPRESSION "warning: ")

fdem_cli_test(dcb_example_run 0
              "stopped by stop.0.: upper_end[.]uy - lower_end[.]uy >= 5 [(]5 at t = 0[.]01025 s[)].*done: [0-9]+ steps in .*final energy error"
              CLEAN ${_dcb_out} FIXTURE cli_dcb_example
              ARGS run ${_dcb_model} --out ${_dcb_out} --threads 1)
set_tests_properties(cli.dcb_example_run PROPERTIES TIMEOUT 300)
fdem_cli_output_test(dcb_example_outputs cli_dcb_example ${_dcb_out} completed
                     PROBES upper_end,lower_end
                     ENERGY_ERROR 1.5e-4) # measured 5.0e-5 (rows from station 100)

if(_fdem_py_ok EQUAL 0)
  add_test(NAME cli.dcb_example_curve
           COMMAND ${FDEM_TEST_PYTHON} ${_dcb_script} ${_dcb_out} --check)
  set_tests_properties(cli.dcb_example_curve PROPERTIES LABELS cli TIMEOUT 120
                       FIXTURES_REQUIRED cli_dcb_example)
  add_test(NAME cli.dcb_example_curve_can_fail
           COMMAND ${FDEM_TEST_PYTHON} ${_dcb_script} ${_dcb_out} --check --GIc 0.75
                   --out ${FDEM_CLI_OUT}/dcb_example_can_fail.png)
  set_tests_properties(cli.dcb_example_curve_can_fail PROPERTIES LABELS cli TIMEOUT 120
                       FIXTURES_REQUIRED cli_dcb_example
                       PASS_REGULAR_EXPRESSION "FAILED: peak: .*FAILED: branch_mean: ")
endif()

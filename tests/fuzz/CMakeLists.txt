# The mutation fuzzer of the input readers (tests/fuzz/mutate_inputs.py):
# mutants of the bundled model, case and mesh files run through `fdem check`
# (a sample also through a 20-step `fdem run`) and `fdem-screen check` (a
# sample also runs); each must end cleanly (no signal, no hang, an exit code
# of docs/cli.md, a one-line "error: " message, no NaN or inf in the outputs
# of a run that succeeds). Label fuzz; in the default suite with a
# bounded budget (300 mutants, docs/verification.md). A longer sweep (within
# the test's 20-minute timeout; run the script itself for more, README.md):
#
#   FDEM_FUZZ_MUTANTS=1000 FDEM_FUZZ_SEED=7 ctest --test-dir build -L fuzz
#
# The files of failing mutants are kept in build/tests/fuzz/work.
execute_process(COMMAND ${FDEM_TEST_PYTHON} -c "import tomllib"
                RESULT_VARIABLE _fuzz_py_ok OUTPUT_QUIET ERROR_QUIET)
if(NOT _fuzz_py_ok EQUAL 0)
  message(WARNING "${FDEM_TEST_PYTHON} has no tomllib (Python >= 3.11): the fuzzer is not registered")
  return()
endif()
set(_fuzz_screen "")
if(FDEM_HAVE_SCREEN)
  set(_fuzz_screen --screen $<TARGET_FILE:fdem_screen_cli>)
endif()
add_test(NAME fuzz.mutate_inputs
         COMMAND ${FDEM_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/mutate_inputs.py
                 --fdem $<TARGET_FILE:fdem_cli> ${_fuzz_screen}
                 --source ${PROJECT_SOURCE_DIR} --work ${CMAKE_CURRENT_BINARY_DIR}/work
                 --jobs 2)
set_tests_properties(fuzz.mutate_inputs PROPERTIES LABELS fuzz TIMEOUT 1200 PROCESSORS 2)

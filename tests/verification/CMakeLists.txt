# tests/verification: the solver against independent solutions (d'Alembert,
# Timoshenko beam theory). Each test prints its convergence table.
fdem_add_gtest(test_verification_wave_bar SOURCES test_wave_bar.cpp LABELS verification)
fdem_add_gtest(test_verification_cantilever SOURCES test_cantilever_vibration.cpp
  LABELS verification)
# DCB and ENF against beam theory: curves (CSV) into build/verification,
# drawn as PNG by verification_delamination_plots. The third mesh of each
# study runs with the label "long", with the second for the convergence
# from 6 to 8 cells (only one label: see fdem_add_gtest).
set(FDEM_VERIFICATION_OUT ${PROJECT_BINARY_DIR}/verification)
fdem_add_gtest(test_verification_delamination
  SOURCES test_delamination.cpp delamination_support.cpp LABELS verification
  PROPERTIES ENVIRONMENT FDEM_VERIFICATION_OUT=${FDEM_VERIFICATION_OUT}
             FIXTURES_SETUP delamination_curves)
fdem_add_gtest(test_verification_delamination_long
  SOURCES test_delamination.cpp delamination_support.cpp LABELS long
  DEFINITIONS FDEM_LONG_VERIFICATION TIMEOUT 2400
  PROPERTIES ENVIRONMENT FDEM_VERIFICATION_OUT=${FDEM_VERIFICATION_OUT})
# The ENF with one parameter changed (not a test): the study behind the
# explanation of the ENF peak in docs/verification.md.
add_executable(delamination_study delamination_study.cpp delamination_support.cpp)
target_link_libraries(delamination_study PRIVATE fdem::fdem CLI11::CLI11)
target_include_directories(delamination_study PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
find_program(FDEM_SYSTEM_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(FDEM_SYSTEM_PYTHON)
  add_test(NAME verification_delamination_plots
    COMMAND ${FDEM_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/workflows/plot_delamination.py
            ${FDEM_VERIFICATION_OUT})
  set_tests_properties(verification_delamination_plots PROPERTIES
    LABELS verification FIXTURES_REQUIRED delamination_curves)
endif()
fdem_add_gtest(test_verification_crack_band SOURCES test_crack_band.cpp LABELS verification)
fdem_add_gtest(test_verification_fragmentation SOURCES test_fragmentation.cpp LABELS verification
  PROPERTIES ENVIRONMENT FDEM_VERIFICATION_OUT=${FDEM_VERIFICATION_OUT})
fdem_add_gtest(test_verification_wave_bar_3d SOURCES test_wave_bar_3d.cpp LABELS verification)
fdem_add_gtest(test_verification_cantilever_3d SOURCES test_cantilever_3d.cpp LABELS verification)
fdem_add_gtest(test_verification_crack_band_3d SOURCES test_crack_band_3d.cpp LABELS verification)
# 3D DCB (non-matching wedge arms, model-file path) against beam theory;
# the mesh study (2, 3, 4 layers per arm) runs with the label "long".
fdem_add_gtest(test_verification_dcb_3d SOURCES test_dcb_3d.cpp delamination_support.cpp LABELS verification
  PROPERTIES ENVIRONMENT FDEM_VERIFICATION_OUT=${FDEM_VERIFICATION_OUT})
fdem_add_gtest(test_verification_dcb_3d_long SOURCES test_dcb_3d.cpp delamination_support.cpp LABELS long
  DEFINITIONS FDEM_LONG_VERIFICATION TIMEOUT 2400
  PROPERTIES ENVIRONMENT FDEM_VERIFICATION_OUT=${FDEM_VERIFICATION_OUT})

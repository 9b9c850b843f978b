# tests/verification: the solver against independent solutions (d'Alembert,
# Timoshenko beam theory). Each test prints its convergence table.
fdem_add_gtest(test_verification_wave_bar SOURCES test_wave_bar.cpp LABELS verification)
fdem_add_gtest(test_verification_cantilever SOURCES test_cantilever_vibration.cpp
  LABELS verification)

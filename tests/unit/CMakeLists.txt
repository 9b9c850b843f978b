fdem_add_gtest(test_unit_material SOURCES test_material.cpp LABELS unit)
fdem_add_gtest(test_unit_solver SOURCES test_solver.cpp LABELS unit)
fdem_add_gtest(test_unit_model_file SOURCES test_model_file.cpp LABELS unit)
fdem_add_gtest(test_unit_contact SOURCES test_contact.cpp LABELS unit)

fdem_add_gtest(test_examples SOURCES test_examples.cpp LABELS example)
target_compile_definitions(test_examples PRIVATE FDEM_BUILD_DIR="${PROJECT_BINARY_DIR}")

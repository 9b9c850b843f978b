# bench: Google Benchmark programs (Release builds only give meaningful numbers).
find_package(benchmark REQUIRED)

add_executable(fdem_bench fdem_bench.cpp)
set_target_properties(fdem_bench PROPERTIES
  OUTPUT_NAME fdem-bench
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(fdem_bench PRIVATE fdem::fdem benchmark::benchmark)

# bench: Google Benchmark programs (Release builds only give meaningful numbers).
find_package(benchmark REQUIRED)

add_executable(fdem_bench fdem_bench.cpp)
set_target_properties(fdem_bench PROPERTIES
  OUTPUT_NAME fdem-bench
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(fdem_bench PRIVATE fdem::fdem benchmark::benchmark)

# fdem-screen-bench: the screen's material point and whole case (issue 6).
if(FDEM_HAVE_SCREEN)
  add_executable(fdem_screen_bench screen_bench.cpp)
  set_target_properties(fdem_screen_bench PROPERTIES
    OUTPUT_NAME fdem-screen-bench
    RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  target_compile_definitions(fdem_screen_bench PRIVATE FDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(fdem_screen_bench PRIVATE fdem::screen fdem::options benchmark::benchmark)
endif()

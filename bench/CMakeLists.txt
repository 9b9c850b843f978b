# bench: Google Benchmark programs (Release builds only give meaningful numbers).
find_package(benchmark REQUIRED)

# fdem-bench: one source file per subject, the shared set-up in common.cpp
# (the only file that calls the library's element sets, contact, bonds,
# material laws and topology changes; see common.h).
add_executable(fdem_bench
  main.cpp
  common.cpp
  elastic_step.cpp
  minimal_loop.cpp
  contact.cpp
  bonded_step.cpp
  failure_step.cpp
  topology.cpp
  solid_step.cpp
  memory.cpp)
set_target_properties(fdem_bench PROPERTIES
  OUTPUT_NAME fdem-bench
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(fdem_bench PRIVATE fdem::fdem benchmark::benchmark)

# bench.smoke: every benchmark runs for a minimal time, exits 0 without an
# error, and every name of bench/benchmarks.txt is printed (a benchmark that
# stops registering, or one not listed there, fails it).
if(FDEM_BUILD_TESTS)
  add_test(NAME bench.smoke
           COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:fdem_bench>
                   -DEXPECTED=${CMAKE_CURRENT_SOURCE_DIR}/benchmarks.txt
                   -DLOG=${CMAKE_CURRENT_BINARY_DIR}/smoke.log
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/smoke.cmake)
  set_tests_properties(bench.smoke PROPERTIES LABELS bench TIMEOUT 900)
endif()

# fdem-screen-bench: the screen's material point and whole case (issue 6).
if(FDEM_HAVE_SCREEN)
  add_executable(fdem_screen_bench screen_bench.cpp)
  set_target_properties(fdem_screen_bench PROPERTIES
    OUTPUT_NAME fdem-screen-bench
    RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  target_compile_definitions(fdem_screen_bench PRIVATE FDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(fdem_screen_bench PRIVATE fdem::screen fdem::options benchmark::benchmark)
endif()

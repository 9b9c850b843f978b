# Tests of fdem-screen (issue 6). The core needs no dolfinx; the analysis
# tests run only where dolfinx is found (scripts/setup.sh installs it).
fdem_add_gtest(test_screen_core SOURCES test_screen_core.cpp LABELS unit)
target_link_libraries(test_screen_core PRIVATE fdem::screen_core)

if(FDEM_HAVE_SCREEN)
  fdem_add_gtest(test_screen SOURCES test_screen.cpp LABELS verification)
  target_link_libraries(test_screen PRIVATE fdem::screen)
endif()

# Compiler options as an interface target: every fdem target links
# fdem_options, nothing is set globally.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# The Developer build type: -O2 -g (set before project() in the top-level
# CMakeLists.txt), strict warnings as errors and libstdc++ assertions below.

option(FDEM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FDEM_NATIVE "Optimise for the build machine (-march=native)" OFF)

add_library(fdem_options INTERFACE)
add_library(fdem::options ALIAS fdem_options)
target_compile_features(fdem_options INTERFACE cxx_std_20)
target_compile_options(fdem_options INTERFACE
  -Wall -Wextra -Wpedantic
  $<$<CONFIG:Developer>:-Werror -Wshadow -Wconversion -Wno-sign-conversion -Wnon-virtual-dtor
    -Wold-style-cast -Wcast-align -Woverloaded-virtual -Wnull-dereference -Wdouble-promotion>)
target_compile_definitions(fdem_options INTERFACE
  $<$<CONFIG:Developer>:_GLIBCXX_ASSERTIONS>)
if(FDEM_NATIVE)
  target_compile_options(fdem_options INTERFACE -march=native)
endif()
if(FDEM_SANITIZE)
  target_compile_options(fdem_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(fdem_options INTERFACE -fsanitize=address,undefined)
endif()

# A project of someone else's that uses an installed fdem (tests/install):
# find_package(fdem) and link fdem::fdem, nothing else from fdem's tree.
cmake_minimum_required(VERSION 3.25)
project(fdem_consumer LANGUAGES C CXX)
find_package(fdem 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE fdem::fdem)
target_compile_definitions(consumer PRIVATE CONSUMER_DATA_DIR="${fdem_DATA_DIR}")

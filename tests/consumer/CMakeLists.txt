# A project outside quadsim that uses the installed package, as docs/python.md §9 shows:
# find_package(quadsim), then link the libraries. Built and run by the test
# Install.ConsumerProject (tests/consumer/run_consumer_test.cmake).
cmake_minimum_required(VERSION 3.22)
project(quadsim_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(quadsim 0.2 REQUIRED)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE quadsim::cli quadsim::engine quadsim::integrators)

# A program outside this tree, built against the installed package (see
# ../install_test.cmake): what a C++ CAM frontend's build does.
cmake_minimum_required(VERSION 3.25)
project(pocketing_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(pocketing 0.1 REQUIRED)
add_executable(pocketing_consumer main.cc)
target_compile_definitions(pocketing_consumer PRIVATE
  POCKETING_FOUND_VERSION="${pocketing_VERSION}")
target_link_libraries(pocketing_consumer PRIVATE pocketing::pocketing)
